# expect-exit: 2
# expect-message: cannot read this value (invalid literal for int()
# An explicit int tag on a non-number.
name: yaml_bad_int
description: !!int 12z
