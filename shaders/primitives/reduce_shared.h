#ifndef E2EGS_SHADERS_PRIMITIVES_REDUCE_SHARED_H
#define E2EGS_SHADERS_PRIMITIVES_REDUCE_SHARED_H
// Sum and max over 32-bit values (float or uint, chosen by specialisation constant). One pass
// reduces up to REDUCE_MAX_GROUPS partials; a second single-workgroup pass reduces those.

#include "common/shared.h"

#define REDUCE_WORKGROUP_SIZE 256
#define REDUCE_ITEMS_PER_THREAD 16
#define REDUCE_MAX_GROUPS 1024

#define REDUCE_BINDING_INPUT 0
#define REDUCE_BINDING_OUTPUT 1

// constant_id 0
#define REDUCE_OP_SUM_FLOAT 0
#define REDUCE_OP_MAX_FLOAT 1
#define REDUCE_OP_SUM_UINT 2
#define REDUCE_OP_MAX_UINT 3

SHARED_BEGIN
struct ReducePush {
  uint count;          // input elements
  uint output_offset;  // where this pass writes its group results
};
SHARED_END
SHARED_CHECK_SIZE(ReducePush, 8);

#endif
