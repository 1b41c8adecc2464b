#ifndef E2EGS_SHADERS_COMMON_COMPUTE_GLSL
#define E2EGS_SHADERS_COMMON_COMPUTE_GLSL
// Indexing helpers every compute kernel uses.
//
// Kernels that use subgroup operations have 1-D workgroups of whole subgroups (the engine checks
// what a device runs for those: engine/primitives/subgroup_probe.hpp). Drivers form subgroups
// along x, so a 2-D workgroup narrower than a subgroup runs partial ones (llvmpipe with 16 lanes
// and 8 columns: subgroups of 8 active lanes that report 16).

#extension GL_KHR_shader_subgroup_basic : require

// Host dispatches fold large 1-D grids into x and y (engine::linear_groups).
uint linear_group_id() { return gl_WorkGroupID.x + gl_WorkGroupID.y * gl_NumWorkGroups.x; }

// Position of this invocation in subgroup order. Vulkan does not promise that subgroups are
// filled in gl_LocalInvocationIndex order, so kernels whose results depend on thread order
// (scans, stable ranking) use this index instead.
uint subgroup_ordered_index() { return gl_SubgroupID * gl_SubgroupSize + gl_SubgroupInvocationID; }

#endif
