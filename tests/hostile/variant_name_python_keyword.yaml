# expect-exit: 2
# expect-message: name: 'class' is a Python keyword
# The wrapper class.py could not be imported (`from class import load` is a syntax error).
include: ../../variants/hiab033_arm.yaml
name: class
