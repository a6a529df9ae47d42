// SPDX-License-Identifier: LGPL-3.0-or-later
#include "render/band_queue.h"

#include <rendergirl/error.h>

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>

namespace rg {

BandQueue::BandQueue(uint32_t width, uint32_t height, uint32_t spp, uint32_t devices, std::vector<uint32_t> bandRows,
                     const std::vector<uint32_t>& rowShares, const std::atomic<bool>& cancel)
    : m_width(width),
      m_height(height),
      m_spp(spp),
      m_bandRows(std::move(bandRows)),
      m_cancel(cancel),
      m_alive(devices, true),
      m_inFlight(devices, 0),
      m_doneSamples(devices, 0),
      m_busyMs(devices, 0.0),
      m_bandWork(devices, 0) {
  m_bandRows.resize(devices, 0);
  if (rowShares.empty()) return;
  if (rowShares.size() != devices)
    throw Error(fmt::format("device split: {} row shares for {} devices", rowShares.size(), devices));
  const uint64_t sum = std::accumulate(rowShares.begin(), rowShares.end(), uint64_t{0});
  if (sum != height) throw Error(fmt::format("device split: row shares add up to {}, the image has {} rows", sum, height));
  uint32_t y = 0;
  for (uint32_t d = 0; d < devices; ++d) {
    const uint32_t step = m_bandRows[d] ? m_bandRows[d] : std::max<uint32_t>(rowShares[d], 1);
    for (uint32_t end = y + rowShares[d]; y < end;) {
      const uint32_t n = std::min(step, end - y);
      m_pending.push_back({y, n, static_cast<int>(d)});
      y += n;
    }
  }
  m_next = height;
}

bool BandQueue::Takeable(const Band& b) const { return b.owner < 0 || !m_alive[b.owner]; }

uint32_t BandQueue::RowsFor(int device) const {
  const uint32_t remaining = m_height - m_next;
  if (m_bandRows[device] > 0) return std::min(m_bandRows[device], remaining);
  const uint32_t alive = static_cast<uint32_t>(std::count(m_alive.begin(), m_alive.end(), true));
  auto rate = [&](size_t d) { return m_busyMs[d] > 0.0 ? static_cast<double>(m_doneSamples[d]) / m_busyMs[d] : 0.0; };
  const double mine = rate(device);
  double rows = 0.0;
  if (mine <= 0.0) {
    // Speed not known yet: about 16k pixels, and no more than half an even share of what is left.
    rows = std::min(16384.0 / m_width, std::ceil(remaining / (2.0 * std::max(alive, 1u))));
  } else {
    double total = 0.0;
    for (size_t d = 0; d < m_alive.size(); ++d)
      if (m_alive[d]) total += rate(d) > 0.0 ? rate(d) : mine;  // an unmeasured device counts as this one
    // One launch (one sample of every row) takes about kTargetLaunchMs; the
    // band (every sample) at most half of this device's share of what is left,
    // so bands shrink towards the end and a slow device takes small ones.
    const double launchRows = mine * kTargetLaunchMs / m_width;
    const double guided = 0.5 * remaining * (mine / total);
    rows = std::min(launchRows, guided);
  }
  return static_cast<uint32_t>(std::clamp(rows, 1.0, static_cast<double>(remaining)));
}

std::optional<Band> BandQueue::Take(int device) {
  std::unique_lock lock(m_mutex);
  for (;;) {
    if (m_cancel.load()) return std::nullopt;
    for (auto it = m_pending.begin(); it != m_pending.end(); ++it) {
      if (it->owner == device || Takeable(*it)) {
        Band b = *it;
        m_pending.erase(it);
        m_inFlight[device] = 1;
        m_bandWork[device] = 0;
        return b;
      }
    }
    if (m_next < m_height) {
      Band b{m_next, RowsFor(device), -1};
      m_next += b.rows;
      m_inFlight[device] = 1;
      m_bandWork[device] = 0;
      return b;
    }
    // Nothing left to cut: done unless a band in flight elsewhere may come back.
    const bool othersBusy = std::any_of(m_inFlight.begin(), m_inFlight.end(), [](uint32_t n) { return n > 0; });
    if (!othersBusy && m_pending.empty()) return std::nullopt;
    // A cancel sets a flag without this lock; look again now and then.
    m_changed.wait_for(lock, std::chrono::milliseconds(50));
  }
}

void BandQueue::Complete(int device, const Band&, double ms) {
  {
    std::lock_guard lock(m_mutex);
    m_inFlight[device] = 0;
    m_doneSamples[device] += m_bandWork[device];
    m_busyMs[device] += ms;
    m_bandWork[device] = 0;
  }
  m_changed.notify_all();
}

void BandQueue::AddWork(int device, uint64_t samples) {
  {
    std::lock_guard lock(m_mutex);
    m_doneWork += samples;
    m_bandWork[device] += samples;
  }
  m_changed.notify_all();
}

void BandQueue::Fail(int device, const std::optional<Band>& band) {
  {
    std::lock_guard lock(m_mutex);
    m_alive[device] = false;
    if (band && m_inFlight[device]) {
      m_doneWork -= m_bandWork[device];
      m_pending.push_front({band->y0, band->rows, -1});
    }
    m_inFlight[device] = 0;
    m_bandWork[device] = 0;
    for (Band& b : m_pending)
      if (b.owner == device) b.owner = -1;
  }
  m_changed.notify_all();
}

void BandQueue::Wake() {
  { std::lock_guard lock(m_mutex); }
  m_changed.notify_all();
}

void BandQueue::Leave(int) {
  {
    std::lock_guard lock(m_mutex);
    ++m_left;
  }
  m_changed.notify_all();
}

uint64_t BandQueue::DoneWork() const {
  std::lock_guard lock(m_mutex);
  return m_doneWork;
}

bool BandQueue::AllLeft() const {
  std::lock_guard lock(m_mutex);
  return m_left == m_alive.size();
}

void BandQueue::WaitForChange(uint64_t seen, double ms) const {
  std::unique_lock lock(m_mutex);
  m_changed.wait_for(lock, std::chrono::duration<double, std::milli>(ms),
                     [&] { return m_doneWork != seen || m_left == m_alive.size(); });
}

}  // namespace rg
