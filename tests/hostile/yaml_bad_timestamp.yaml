# expect-exit: 2
# expect-message: cannot read this value (month must be in 1..12)
# An implicit timestamp that is no date.
name: yaml_bad_timestamp
description: 2001-13-45
