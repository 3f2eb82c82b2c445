"""Output: atomic files (EXR, PNG, JSON, CSV), terminal and HTML tables, previews, reports."""
