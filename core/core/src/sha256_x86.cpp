#include <cstdlib>
#include <cstring>

#include "anacal/core/detail/sha256_blocks.h"

#if defined(__x86_64__) && defined(__GNUC__)
#include <cpuid.h>
#include <immintrin.h>
#define ANACAL_SHA_NI 1
#endif

namespace anacal::core::sha256_detail {

#ifdef ANACAL_SHA_NI
namespace {

// Four rounds t..t+3: the message words plus constants, two rounds per sha256rnds2. The two state
// registers swap roles after each call (the new CDGH is the old ABEF), hence the crossed arguments.
__attribute__((target("sha,sse4.1,ssse3"))) inline void four_rounds(__m128i& abef, __m128i& cdgh, __m128i words,
                                                                   int t) {
  __m128i wk = _mm_add_epi32(words, _mm_loadu_si128(reinterpret_cast<const __m128i*>(&kRound[t])));
  cdgh = _mm_sha256rnds2_epu32(cdgh, abef, wk);
  wk = _mm_shuffle_epi32(wk, 0x0E);
  abef = _mm_sha256rnds2_epu32(abef, cdgh, wk);
}

__attribute__((target("sha,sse4.1,ssse3"))) void compress_sha_ni(State& state, const std::uint8_t* data,
                                                                  std::size_t blocks) {
  // state_ holds a..h; the instructions want the words as ABEF and CDGH (high to low lanes).
  const __m128i abcd = _mm_shuffle_epi32(_mm_loadu_si128(reinterpret_cast<const __m128i*>(&state[0])), 0xB1);
  const __m128i efgh = _mm_shuffle_epi32(_mm_loadu_si128(reinterpret_cast<const __m128i*>(&state[4])), 0x1B);
  __m128i abef = _mm_alignr_epi8(abcd, efgh, 8);
  __m128i cdgh = _mm_blend_epi16(efgh, abcd, 0xF0);
  const __m128i big_endian = _mm_set_epi64x(0x0c0d0e0f08090a0bLL, 0x0405060700010203LL);

  for (; blocks > 0; --blocks, data += 64) {
    const __m128i abef_in = abef, cdgh_in = cdgh;
    __m128i w[4];
    for (int i = 0; i < 4; ++i) {
      w[i] = _mm_shuffle_epi8(_mm_loadu_si128(reinterpret_cast<const __m128i*>(data + 16 * i)), big_endian);
      four_rounds(abef, cdgh, w[i], 4 * i);
    }
    // w[t] = s1(w[t-2]) + w[t-7] + s0(w[t-15]) + w[t-16], four words at a time in a ring of four.
    for (int i = 4; i < 16; ++i) {
      const __m128i& w4 = w[i & 3];            // words t-16..t-13, replaced by t..t+3
      const __m128i& w3 = w[(i + 1) & 3];      // t-12..t-9
      const __m128i& w2 = w[(i + 2) & 3];      // t-8..t-5
      const __m128i& w1 = w[(i + 3) & 3];      // t-4..t-1
      __m128i next = _mm_add_epi32(_mm_sha256msg1_epu32(w4, w3), _mm_alignr_epi8(w1, w2, 4));
      next = _mm_sha256msg2_epu32(next, w1);
      w[i & 3] = next;
      four_rounds(abef, cdgh, next, 4 * i);
    }
    abef = _mm_add_epi32(abef, abef_in);
    cdgh = _mm_add_epi32(cdgh, cdgh_in);
  }

  const __m128i feba = _mm_shuffle_epi32(abef, 0x1B);
  const __m128i dchg = _mm_shuffle_epi32(cdgh, 0xB1);
  _mm_storeu_si128(reinterpret_cast<__m128i*>(&state[0]), _mm_blend_epi16(feba, dchg, 0xF0));
  _mm_storeu_si128(reinterpret_cast<__m128i*>(&state[4]), _mm_alignr_epi8(dchg, feba, 8));
}

bool cpu_has_sha_ni() {
  unsigned a = 0, b = 0, c = 0, d = 0;
  if (!__get_cpuid(1, &a, &b, &c, &d)) return false;
  const bool ssse3 = c & (1u << 9), sse41 = c & (1u << 19);
  if (!__get_cpuid_count(7, 0, &a, &b, &c, &d)) return false;
  return ssse3 && sse41 && (b & (1u << 29));
}

}  // namespace

BlockFunction hardware_compress() {
  static const BlockFunction f = cpu_has_sha_ni() ? &compress_sha_ni : nullptr;
  return f;
}
#else
BlockFunction hardware_compress() { return nullptr; }
#endif

BlockFunction selected_compress() {
  static const BlockFunction f = [] {
    const char* forced = std::getenv("ANACAL_SHA256");
    const BlockFunction hw = hardware_compress();
    return (hw && !(forced && std::strcmp(forced, "portable") == 0)) ? hw : &compress_portable;
  }();
  return f;
}

}  // namespace anacal::core::sha256_detail
