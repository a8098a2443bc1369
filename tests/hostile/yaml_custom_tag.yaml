# expect-exit: 2
# expect-message: unsupported YAML tag '!custom'
# An application tag.
name: yaml_custom_tag
description: !custom text
