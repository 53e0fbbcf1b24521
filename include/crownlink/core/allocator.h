#pragma once
/// @file allocator.h
/// The C library allocator's setting for the design loop, applied once by each program's main().

namespace crownlink {

/// Lets the C library keep freed memory for the next allocation instead of returning it to the kernel.
///
/// An L-FFD update allocates and frees the same large arrays every time (about 180 MB of them at 250k
/// vertices). By default glibc gives large freed blocks back (munmap, or trimming the heap's top) and the
/// next update faults them in again page by page: 46,000 page faults per 250k update, about 7 % of its
/// time (docs/performance.md). This fixes glibc's otherwise adaptive thresholds: blocks below 32 MiB come
/// from the heap, and the heap is trimmed only above 1 GiB free. The process then keeps up to its peak
/// (about 1.1 GB for a 250k design, as before). Call it at the start of main(), before any thread starts;
/// a library never calls it for its host program.
/// @return true when applied; false where it does not apply (not glibc, or a sanitizer's allocator).
bool keep_freed_memory();

}  // namespace crownlink
