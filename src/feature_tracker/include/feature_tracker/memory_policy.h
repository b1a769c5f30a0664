// Process-wide heap policy for the front end's processes (the node, the nodelet manager, ft_bench).
#pragma once

namespace feature_tracker {

// Keeps freed heap memory in the process (glibc: no trimming below 128 MB, no mmap below 16 MB) so that OpenCV's
// per-frame temporaries, e.g. the ~2.5 MB of Shi-Tomasi covariance images of every detection, are recycled instead
// of being page-faulted in and zeroed by the kernel again: ~0.5 ms of CPU per detection frame with ft_bench.
// Costs at most the peak heap size in resident memory. Returns false where it is not available (non-glibc).
bool retainFreedMemory();

}  // namespace feature_tracker
