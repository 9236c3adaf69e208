// Time per frame of the N1 codec (placeholder, filled in below).
#include <benchmark/benchmark.h>
