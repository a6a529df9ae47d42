// SPDX-License-Identifier: LGPL-3.0-or-later
// The device lays out every shared struct exactly as the host does: the probe
// kernel's sizeof/offsetof answers equal rg_layout_probe() compiled by C++.
#include <gtest/gtest.h>

#include <cstdint>
#include <vector>

#include "shared/rg_probe.h"
#include "support/shared_renderer.h"

namespace rg::test {
namespace {

TEST(DeviceLayout, ProbeMatchesTheHostElementByElement) {
  RG_REQUIRE_RENDERER(renderer);
  std::vector<uint32_t> host(RG_LAYOUT_PROBE_SIZE, 0xDEADBEEFu);
  rg_layout_probe(host.data());
  const std::vector<uint32_t> device = renderer->ProbeLayout();
  ASSERT_EQ(device.size(), host.size());
  for (size_t i = 0; i < host.size(); ++i) {
    EXPECT_NE(host[i], 0xDEADBEEFu) << "probe entry " << i << " not written on the host";
    EXPECT_EQ(device[i], host[i]) << "probe entry " << i << " (see kernels/shared/rg_probe.h)";
  }
}

}  // namespace
}  // namespace rg::test
