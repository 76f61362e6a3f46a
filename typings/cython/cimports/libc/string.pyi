# <string.h>: memcpy, for the bits of a double (compiled code only).

from cython import p_void

def memcpy(dst: p_void, src: p_void, n: int, /) -> p_void: ...
