/* Definitions shared by every element header, for OpenCL C and for C++ (lib/cl/element_shim.h).
 * SS_FN marks an element function, SS_GLOBAL a pointer into device memory (empty in C++). */
#ifndef SHELLSPLINE_ELEMENT_COMMON_H
#define SHELLSPLINE_ELEMENT_COMMON_H

#ifdef __OPENCL_C_VERSION__
#pragma OPENCL EXTENSION cl_khr_fp64 : enable
/* Plain inline: forcing every element function inline (always_inline or static) makes PoCL's
 * energy work-group functions overflow their stack. Per-work-item entry points that PoCL would
 * otherwise call out of line use SS_ENTRY_FN. */
#define SS_FN inline
#define SS_ENTRY_FN static inline __attribute__((always_inline))
#define SS_GLOBAL __global
#define make_double3(x, y, z) ((double3)((x), (y), (z)))
#else
#define SS_FN inline
#define SS_ENTRY_FN inline
#define SS_GLOBAL
#endif

/* Marks the absent fourth vertex of a boundary edge's bending stencil. */
#define SS_NO_INDEX 0xffffffffu

#endif
