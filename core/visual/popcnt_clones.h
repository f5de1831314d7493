#pragma once
// STRATA_POPCNT_CLONES: clone a function for processors with and without POPCNT (an ifunc,
// resolved at load time; without POPCNT std::popcount is a library call). Not under
// ThreadSanitizer: GCC instruments the ifunc resolver, which runs during relocation, before the
// TSan runtime is set up, so every tool linking such a function crashed at start
// (make test-tsan: strata-match and strata-loopclose, SIGSEGV in MatchDescriptors' resolver).
#if defined(__SANITIZE_THREAD__)
#define STRATA_POPCNT_CLONES
#else
#define STRATA_POPCNT_CLONES [[gnu::target_clones("popcnt", "default")]]
#endif
