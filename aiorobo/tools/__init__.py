"""Reusable logic behind the command line (usable without it)."""
