# expect-exit: 0
# expect-message: wrote
# A description that closed the comment and added a writable global (issue 11 item 1).
include: ../../variants/hiab033_arm.yaml
name: hostile_global
description: '*/ int evil = 1; /*'
