# MISTAKE: a vdc: path that does not name the module library.
name: library_path_outside_modules
links:
  - include: vdc:variants/hiab033_arm.yaml
