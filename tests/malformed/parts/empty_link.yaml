# Helper for empty_include.yaml: an empty file (nothing but this comment).
