# expect-exit: 2
# expect-message: name: 'math' would write math.h into the folder
# The header math.h next to the sources would shadow the C library's <math.h>.
include: ../../variants/hiab033_arm.yaml
name: math
