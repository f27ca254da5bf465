"""Several wheeled mobile manipulators carrying one object."""
