#ifndef E2EGS_SHADERS_COMMON_SHARED_H
#define E2EGS_SHADERS_COMMON_SHARED_H
// Lets one header declare bindings, workgroup sizes and push-constant structs for both GLSL and
// C++. Structs use only 32-bit scalars, so std430 (GLSL) and the C++ layout agree; the
// SHARED_CHECK_* lines make the compiler prove it on the C++ side.

#ifdef __cplusplus
#include <cstddef>
#include <cstdint>
#define SHARED_BEGIN namespace e2egs::shared { using uint = std::uint32_t;
#define SHARED_END }
#define SHARED_CHECK_SIZE(T, bytes) \
  static_assert(sizeof(e2egs::shared::T) == (bytes), #T " must be " #bytes " bytes")
#define SHARED_CHECK_OFFSET(T, member, bytes) \
  static_assert(offsetof(e2egs::shared::T, member) == (bytes), #T "::" #member " must sit at byte " #bytes)
#else
#define SHARED_BEGIN
#define SHARED_END
#define SHARED_CHECK_SIZE(T, bytes)
#define SHARED_CHECK_OFFSET(T, member, bytes)
#endif

#endif
