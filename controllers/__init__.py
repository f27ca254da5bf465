"""Tracking laws for wheeled mobile manipulators (they use :mod:`wmm_pin`, never the reverse)."""
