// SPDX-License-Identifier: LGPL-3.0-or-later
// Shares the rows of one frame among several devices: each device's thread
// takes a band of rows, renders every sample of it and hands it back. Band
// sizes follow each device's measured speed, shrinking towards the end of the
// frame so that no device holds the others up; a failed device's band goes
// back to the queue for the others. Pure C++ (no OpenCL), so its rules are
// tested without a device.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <mutex>
#include <optional>
#include <vector>

namespace rg {

/// Rows [y0, y0 + rows) of the frame.
struct Band {
  uint32_t y0 = 0;
  uint32_t rows = 0;
  int owner = -1;  ///< the only device that may take it (static split); -1: any
};

class BandQueue {
 public:
  /// Launches are sized to take about this long on the device that runs them.
  static constexpr double kTargetLaunchMs = 40.0;

  /// `width` x `height` pixels with `spp` samples each, shared by `devices`.
  /// `bandRows` fixes the rows of each device's bands (0: from its speed);
  /// `rowShares`, when not empty, gives each device its consecutive rows.
  /// `cancel` ends Take() for everyone.
  BandQueue(uint32_t width, uint32_t height, uint32_t spp, uint32_t devices, std::vector<uint32_t> bandRows,
            const std::vector<uint32_t>& rowShares, const std::atomic<bool>& cancel);

  /// The next band for `device`, waiting while others still have bands in
  /// flight that may come back; nullopt when the frame is done or cancelled.
  std::optional<Band> Take(int device);
  /// `device` finished `band` (all its samples) in `ms` of host time.
  void Complete(int device, const Band& band, double ms);
  /// `samples` more pixel samples were rendered (progress; `device` may still lose them).
  void AddWork(int device, uint64_t samples);
  /// `device` failed; `band` (when it held one) goes back to the queue, the
  /// device's owned bands go to anyone, and its unfinished work leaves the progress.
  void Fail(int device, const std::optional<Band>& band);
  /// Wakes waiting takers (after a cancel).
  void Wake();
  /// `device`'s thread is done (after its last Take() or its Fail()).
  void Leave(int device);

  /// Work done over all devices (pixel samples, AOV pixels counted as one), for progress.
  uint64_t DoneWork() const;
  /// True when every device's thread has left.
  bool AllLeft() const;
  /// Blocks until the done work differs from `seen`, every thread has left, or `ms` passes.
  void WaitForChange(uint64_t seen, double ms) const;

 private:
  uint32_t RowsFor(int device) const;  // with m_mutex held
  bool Takeable(const Band& b) const;

  mutable std::mutex m_mutex;
  mutable std::condition_variable m_changed;
  const uint32_t m_width, m_height, m_spp;
  std::vector<uint32_t> m_bandRows;
  const std::atomic<bool>& m_cancel;
  uint32_t m_next = 0;              // rows below it are cut into bands
  std::deque<Band> m_pending;       // cut bands not taken yet (static split, failures)
  std::vector<bool> m_alive;
  std::vector<uint32_t> m_inFlight;  // bands each device holds (0 or 1)
  std::vector<uint64_t> m_doneSamples;   // work per device this frame, for rates
  std::vector<double> m_busyMs;
  std::vector<uint64_t> m_bandWork;  // samples of the band in flight, rendered so far
  uint64_t m_doneWork = 0;
  uint32_t m_left = 0;
};

}  // namespace rg
