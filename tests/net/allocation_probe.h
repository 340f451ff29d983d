// Measures the largest single operator-new allocation made while a probe is alive (this test
// binary replaces the global operator new). Proves the framing never allocates from a length a
// peer merely claims. The replacement records only while a probe exists, one at a time, so the
// switch is scoped to the test that creates it.
#pragma once

#include <cstddef>

namespace zc::net::testing {

class AllocationProbe {
 public:
  AllocationProbe();   // starts recording, from zero
  ~AllocationProbe();  // stops
  AllocationProbe(const AllocationProbe&) = delete;
  AllocationProbe& operator=(const AllocationProbe&) = delete;
  size_t largest() const;  // bytes
};

}  // namespace zc::net::testing
