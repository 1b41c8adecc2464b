#ifndef E2EGS_SHADERS_PRIMITIVES_RADIX_SORT_SHARED_H
#define E2EGS_SHADERS_PRIMITIVES_RADIX_SORT_SHARED_H
// Stable least-significant-digit radix sort of (uint32 key, uint32 value) pairs, 4 bits a pass.
// Each pass: radix_histogram counts digits per tile into hist[digit * tile_count + tile]; an
// exclusive scan of hist (digit-major, so tiles keep their order) gives every (digit, tile) its
// first output slot; radix_scatter ranks each tile's elements stably and writes them there.

#include "common/shared.h"

#define RADIX_WORKGROUP_SIZE 256
#define RADIX_ITEMS_PER_THREAD 8
#define RADIX_TILE_ELEMENTS (RADIX_WORKGROUP_SIZE * RADIX_ITEMS_PER_THREAD)
#define RADIX_DIGIT_BITS 4
#define RADIX_BINS 16

// radix_histogram
#define RADIX_HIST_BINDING_KEYS 0
#define RADIX_HIST_BINDING_HISTOGRAM 1
// radix_scatter
#define RADIX_SCATTER_BINDING_KEYS_IN 0
#define RADIX_SCATTER_BINDING_VALUES_IN 1
#define RADIX_SCATTER_BINDING_OFFSETS 2
#define RADIX_SCATTER_BINDING_KEYS_OUT 3
#define RADIX_SCATTER_BINDING_VALUES_OUT 4

SHARED_BEGIN
struct RadixPush {
  uint count;       // pairs to sort
  uint tile_count;  // ceil(count / RADIX_TILE_ELEMENTS)
  uint shift;       // lowest key bit of this pass's digit
  uint digit_mask;  // (1 << bits of this pass) - 1; the last pass may use fewer than 4 bits
};
SHARED_END
SHARED_CHECK_SIZE(RadixPush, 16);
SHARED_CHECK_OFFSET(RadixPush, shift, 8);

#endif
