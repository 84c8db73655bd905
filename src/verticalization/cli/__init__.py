"""The ``verticalization`` command line."""
