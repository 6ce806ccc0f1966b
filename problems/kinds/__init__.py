"""Kind-specific sections of problem files (one module per kind)."""
