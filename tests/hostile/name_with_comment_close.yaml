# expect-exit: 2
# expect-message: name: String should match pattern
# A name is an identifier: text that could end a comment or a string is refused at load.
include: ../../variants/hiab033_arm.yaml
name: "arm*/int"
