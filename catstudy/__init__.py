"""catstudy: parameter studies of railway catenary-pantograph dynamics."""
__version__ = "0.1.0"
