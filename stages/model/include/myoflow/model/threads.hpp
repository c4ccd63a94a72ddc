#pragma once
// How many threads the networks' training uses: 1 or 2 (the default on a machine with two or
// more cores; MYOFLOW_THREADS=1 in the environment starts at 1). Large matrix products are split
// by rows or columns and every element keeps its single FMA chain; the layers' element loops
// (im2col, col2im, batch norm, LeakyReLU, dropout) are split by examples, rows or channels, and
// every channel's sum keeps its order. So results are bit-identical for any setting: the thread
// count changes speed, never numbers. Batch-1 inference is never split.

namespace myoflow::model {

void set_threads(int n) noexcept;  // values above 2 mean 2, below 1 mean 1
int threads() noexcept;

}  // namespace myoflow::model
