# MISTAKE: empty file (nothing but this comment).
