# expect-exit: 2
# expect-message: name: 'stdint' would write stdint.h into the folder
include: ../../variants/hiab033_arm.yaml
name: stdint
