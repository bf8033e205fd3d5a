"""dcmdt: an open, validation-first digital twin of the Dynamic Colon Model."""
__version__ = "0.1.0"
