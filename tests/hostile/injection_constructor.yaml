# expect-exit: 0
# expect-message: wrote
# The payload of issue 11 item 1: a description that closed the header comment and added
# a constructor calling system(). It composes, with the text escaped inside the comment
# (tests/test_escaping.py builds it strictly and checks nm: no constructor, no new symbol).
include: ../../variants/hiab033_arm.yaml
name: hostile_constructor
description: 'crane arm */ extern int system(const char *); __attribute__((constructor)) static void pwn(void) { system("id > /tmp/x"); } /* fixed base'
