// SPDX-License-Identifier: LGPL-3.0-or-later
#pragma once

#include <rendergirl/device.h>
#include <rendergirl/frame.h>
#include <rendergirl/render_types.h>
#include <rendergirl/scene.h>
#include <rendergirl/settings.h>
#include <rendergirl/snapshot.h>

#include <atomic>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <vector>

namespace rg {

/// Renders SceneSnapshots through OpenCL on one device or several (Open("all"),
/// Open("0,2")): each device renders bands of rows with all their samples, so
/// the image is the same whatever the split. No OpenCL work is done
/// in the destructor's absence of Shutdown(): call Shutdown() (or let the
/// RenderGirlShared facade do so) before the ICD loader unloads.
class Renderer {
 public:
  Renderer();
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  /// Opens the device chosen by `spec` (see SelectDevice), builds (or loads from
  /// the on-disk cache) the kernels. Throws rg::Error with the compiler log on a
  /// build failure, or naming the spec when no device matches. A spec naming
  /// several devices (see SelectDevices: "all", "0,2", "cpu/2") opens one
  /// context and queue on each; one that fails to open is left out with a
  /// warning, and Open() throws only when none opens.
  void Open(const std::string& spec = {});
  /// True after a successful Open().
  bool IsOpen() const;
  /// The open device (the first of several); throws when none is open.
  const DeviceInfo& Device() const;
  /// Every open device, in the order Render() numbers them (empty when closed).
  /// A device that fails mid-frame is released and leaves this list.
  std::vector<DeviceInfo> Devices() const;
  /// How the next renders share rows among several devices; kept across Open().
  void SetDeviceSplit(DeviceSplit split);
  /// Releases every OpenCL object. Idempotent.
  void Shutdown();
  /// True when the last Open() loaded its program from the on-disk cache (on every device).
  bool KernelsFromCache() const;
  /// Treats the device as having at most `bytes` of memory and of single
  /// allocation (0, the default: what the device reports); kept across Open().
  /// Work over it is refused with a message naming the sizes before anything
  /// is allocated.
  void SetMemoryLimit(uint64_t bytes);

  /// Renders the snapshot. Checks settings and memory needs before allocating
  /// anything. On Cancel() returns the samples finished so far with
  /// Frame::complete false. When an OpenCL call fails (rg::Error::ClCode() is
  /// not 0, e.g. a lost device) every OpenCL object is released and IsOpen()
  /// turns false: Open() again to go on. Trace() and TimeTraceOnly() do the same.
  /// On several devices a device that fails mid-frame is released with a
  /// warning naming it and its rows are rendered by the others; Render() throws
  /// (as above) only when every device failed. `progress` is called on the
  /// thread that called Render(), with the work done over all devices.
  /// Trace(), TimeTraceOnly() and ProbeLayout() use the first device.
  Frame Render(const SceneSnapshot& snapshot, const Camera& camera, const RenderSettings& settings,
               const ProgressFn& progress = {});
  /// The same render into `frame`, reusing its buffers: a front end that
  /// renders frame after frame (animation, benchmarks) saves the allocation,
  /// page faults and zeroing of a fresh image, which on a GPU cost more than
  /// the kernels at 4K. `frame` is cleared when the render throws.
  void Render(const SceneSnapshot& snapshot, const Camera& camera, const RenderSettings& settings, Frame& frame,
              const ProgressFn& progress = {});
  /// Closest (or any, with anyHit) hits of arbitrary rays; for tests and benchmarks.
  std::vector<RgHit> Trace(const SceneSnapshot& snapshot, std::span<const RgRay> rays, bool anyHit = false);
  /// The same hits into `hits`, resized to rays.size(): a caller that traces
  /// batch after batch of one size keeps the vector's storage, without the
  /// allocation, page faults and zeroing of a fresh one (on a CPU device the
  /// kernel writes into it in place). `hits` is cleared when the trace throws.
  void Trace(const SceneSnapshot& snapshot, std::span<const RgRay> rays, std::vector<RgHit>& hits,
             bool anyHit = false);
  /// Times `repeat` launches of closest-hit primary rays without shading;
  /// returns per-launch kernel milliseconds.
  std::vector<double> TimeTraceOnly(const SceneSnapshot& snapshot, const Camera& camera,
                                    const RenderSettings& settings, uint32_t repeat);
  /// Asks a render in progress (on another thread) to stop after the current
  /// launch; made while no render runs, it stops the next render at once.
  void Cancel();
  /// Forgets a Cancel() that no render has consumed yet.
  void ResetCancel();
  /// True while a Cancel() waits to be consumed by a render.
  bool CancelRequested() const;
  /// Figures of the last Render().
  const RenderStats& LastStats() const;
  /// Runs the layout probe kernel: sizeof of each shared struct on the device,
  /// in the order listed in kernels/rg_probe.cl.
  std::vector<uint32_t> ProbeLayout();

 private:
  void RenderBands(const SceneSnapshot& snapshot, const Camera& camera, const RenderSettings& settings, Frame& frame,
                   const ProgressFn& progress);
  void TraceOnFirst(const SceneSnapshot& snapshot, std::span<const RgRay> rays, std::vector<RgHit>& hits,
                    bool anyHit);
  struct Impl;
  std::unique_ptr<Impl> m_impl;
};

}  // namespace rg
