# expect-exit: 0
# expect-message: wrote
# Template syntax, a make function call, quotes, non-ASCII, a NUL and other control characters.
include: ../../variants/hiab033_arm.yaml
name: hostile_text
description: "{{ prefix }} {% raw %} $(shell touch /tmp/pwned) `id` \" ' Kran \u00fcber M\u00fchle \u2014 \U0001F3D7 \0 \x07 \t end"
