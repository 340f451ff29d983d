// Measures the largest single operator-new allocation made while a probe is alive (this test
// binary replaces the global operator new). Proves the framing never allocates from a length a
// peer merely claims.
#pragma once

#include <cstddef>

namespace zc::net::testing {

class AllocationProbe {
 public:
  AllocationProbe();
  size_t largest() const;  // bytes
};

}  // namespace zc::net::testing
