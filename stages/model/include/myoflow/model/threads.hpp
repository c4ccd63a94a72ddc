#pragma once
// How many threads the networks' large matrix products use: 1 or 2 (the default on a machine
// with two or more cores; MYOFLOW_THREADS=1 in the environment starts at 1). Products are split
// by rows and every element keeps its single FMA chain, so results are bit-identical for any
// setting: the thread count changes speed, never numbers. Batch-1 inference is never split.

namespace myoflow::model {

void set_threads(int n) noexcept;  // values above 2 mean 2, below 1 mean 1
int threads() noexcept;

}  // namespace myoflow::model
