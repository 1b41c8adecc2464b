#ifndef E2EGS_SHADERS_PRIMITIVES_SCAN_SHARED_H
#define E2EGS_SHADERS_PRIMITIVES_SCAN_SHARED_H
// Exclusive prefix sum of uint32: scan_blocks scans blocks of SCAN_BLOCK_ELEMENTS and writes each
// block's total; the host scans the totals (recursively) and scan_add adds them back.

#include "common/shared.h"

#define SCAN_WORKGROUP_SIZE 256
#define SCAN_ITEMS_PER_THREAD 8
#define SCAN_BLOCK_ELEMENTS (SCAN_WORKGROUP_SIZE * SCAN_ITEMS_PER_THREAD)

// scan_blocks
#define SCAN_BINDING_INPUT 0
#define SCAN_BINDING_OUTPUT 1
#define SCAN_BINDING_BLOCK_SUMS 2
// scan_add
#define SCAN_ADD_BINDING_DATA 0
#define SCAN_ADD_BINDING_BLOCK_OFFSETS 1

SHARED_BEGIN
struct ScanPush {
  uint count;        // elements to scan
  uint block_count;  // ceil(count / SCAN_BLOCK_ELEMENTS)
};
SHARED_END
SHARED_CHECK_SIZE(ScanPush, 8);

#endif
