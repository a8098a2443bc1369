# MISTAKE: includes an empty file (parts/empty_link.yaml) as a link.
name: empty_include
links:
  - include: parts/empty_link.yaml
