# expect-exit: 2
# expect-message: unsupported YAML tag
# A Python object tag (SafeLoader would refuse it with a traceback on a scalar).
name: yaml_python_tag
description: !!python/name:os.system
