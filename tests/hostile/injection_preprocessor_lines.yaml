# expect-exit: 0
# expect-message: wrote
# Newlines, a preprocessor line, a backslash line splice that would rebuild "*/" on the next
# line, the trigraph ??/ (a backslash under -std=c99 -trigraphs) and a nested comment opener.
include: ../../variants/hiab033_arm.yaml
name: hostile_lines
description: "arm *\\\n/ int spliced;\n#include <stdio.h>\n#define step evil\n*??/\n/ int trigraph; /* nested // line \\"
