// handsynth (internal to host/eval): one move-only owner per OpenCL handle (rule of zero:
// nothing is released twice, nothing leaks on an error path). In a process that inherited the
// runtime through fork the handles are leaked instead: releasing them would wait on the
// parent's device threads (host/eval/cl_fork.h).
#pragma once

#include "host/eval/cl_fork.h"

#include <CL/cl.h>

#include <utility>

namespace hs {

template <class Handle, cl_int (*Release)(Handle)> class ClHandle {
public:
  ClHandle() = default;
  explicit ClHandle(Handle handle) : handle_(handle) {}
  ~ClHandle() { reset(); }
  ClHandle(ClHandle&& other) noexcept : handle_(std::exchange(other.handle_, nullptr)) {}
  ClHandle& operator=(ClHandle&& other) noexcept {
    if (this != &other) {
      reset();
      handle_ = std::exchange(other.handle_, nullptr);
    }
    return *this;
  }
  ClHandle(const ClHandle&) = delete;
  ClHandle& operator=(const ClHandle&) = delete;

  Handle get() const { return handle_; }
  // For clSetKernelArg, which takes the address of the handle.
  const Handle* address() const { return &handle_; }
  explicit operator bool() const { return handle_ != nullptr; }
  void reset(Handle handle = nullptr) {
    if (handle_ && !openClInheritedThroughFork()) Release(handle_);
    handle_ = handle;
  }

private:
  Handle handle_ = nullptr;
};

using ClContext = ClHandle<cl_context, clReleaseContext>;
using ClQueue = ClHandle<cl_command_queue, clReleaseCommandQueue>;
using ClProgram = ClHandle<cl_program, clReleaseProgram>;
using ClKernel = ClHandle<cl_kernel, clReleaseKernel>;
using ClMem = ClHandle<cl_mem, clReleaseMemObject>;

} // namespace hs
