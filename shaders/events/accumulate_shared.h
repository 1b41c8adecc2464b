#ifndef E2EGS_SHADERS_EVENTS_ACCUMULATE_SHARED_H
#define E2EGS_SHADERS_EVENTS_ACCUMULATE_SHARED_H
// Event maps over windows of a device-resident event stream. accumulate_count adds each event of
// each window to its pixel's positive or negative count (integer atomics: exact and
// order-independent); accumulate_finalize turns counts into E = C+ * n+ - C- * n-.
//
// Events are packed into one uint each: x in bits 0-15, y in bits 16-30, polarity in bit 31
// (1 = brightness increase). Windows are event-index ranges [begin, end) into that stream.
// Count planes: counts[((replica * windows + window) * 2 + polarity) * pixels + p], polarity 0
// positive, 1 negative; finalize folds every replica into replica 0, which is the reported count.
// Maps: maps[window * pixels + p], row-major.
//
// Replicas exist for CPU devices: lavapipe hands each thread a contiguous slice of the grid, and
// two cores incrementing the same map bounce its cache lines between them (36 M events/s on one
// map against 137 M with one replica per slice, 2 cores, 10 M events). A workgroup counts into
// the replica of its grid slice. GPUs resolve atomics in L2 and use one replica.

#include "common/shared.h"

#define ACCUMULATE_WORKGROUP_SIZE 256
#define ACCUMULATE_EVENTS_PER_THREAD 16
#define ACCUMULATE_EVENTS_PER_GROUP (ACCUMULATE_WORKGROUP_SIZE * ACCUMULATE_EVENTS_PER_THREAD)
#define ACCUMULATE_FINALIZE_WORKGROUP_SIZE 256

#define EVENT_X_MASK 0xFFFFu
#define EVENT_Y_SHIFT 16u
#define EVENT_Y_MASK 0x7FFFu
#define EVENT_POLARITY_BIT 0x80000000u
#define EVENT_MAX_WIDTH 65535u
#define EVENT_MAX_HEIGHT 32767u

// accumulate_count
#define ACCUMULATE_BINDING_EVENTS 0
#define ACCUMULATE_BINDING_WINDOWS 1
#define ACCUMULATE_BINDING_COUNTS 2
// accumulate_finalize
#define FINALIZE_BINDING_COUNTS 0
#define FINALIZE_BINDING_MAPS 1

SHARED_BEGIN
struct EventWindow {
  uint begin;  // first event index
  uint end;    // one past the last event index
};

struct AccumulatePush {
  uint width;
  uint height;
  uint window_count;
  uint groups_per_window;  // ceil(longest window / ACCUMULATE_EVENTS_PER_GROUP)
  uint replicas;           // count-plane copies, >= 1
};

struct FinalizePush {
  uint pixels;  // width * height
  uint window_count;
  uint replicas;
  float contrast_positive;
  float contrast_negative;
};
SHARED_END
SHARED_CHECK_SIZE(EventWindow, 8);
SHARED_CHECK_SIZE(AccumulatePush, 20);
SHARED_CHECK_SIZE(FinalizePush, 20);
SHARED_CHECK_OFFSET(FinalizePush, contrast_positive, 12);

#endif
