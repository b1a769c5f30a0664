// A nodelet's callbacks on a queue and thread of its own instead of the nodelet manager's.
//
// The manager hands every message through its dispatcher thread to one of its workers: two thread wake-ups per
// message (about 1000 per second with the 200 Hz IMU subscribed twice), each a context switch that costs tens of
// microseconds on a virtual machine (docs/benchmarks.md "Timing"). With its own queue and spinner thread, a
// message wakes one thread, as in a plain node; the callbacks of the nodelet still run one at a time, and
// publications between nodelets of one manager stay zero-copy (that does not depend on the queue).
// Teardown order: stop() first, then destroy what subscribed through handle(), then this. roscpp's subscriptions
// add callbacks to the queue from its own threads until they are destroyed, so the queue must outlive them.
#pragma once

#include <ros/callback_queue.h>
#include <ros/node_handle.h>
#include <ros/spinner.h>

namespace vins_core {

class CallbackThread {
 public:
  CallbackThread() : spinner_(1, &queue_) {}
  ~CallbackThread() { stop(); }
  CallbackThread(const CallbackThread&) = delete;
  CallbackThread& operator=(const CallbackThread&) = delete;

  // A copy of nh whose subscriptions (made after this call) deliver to this thread.
  ros::NodeHandle handle(const ros::NodeHandle& nh) {
    ros::NodeHandle own(nh);
    own.setCallbackQueue(&queue_);
    return own;
  }
  // Starts the thread (after the subscriptions: callbacks queued before run then).
  void start() { spinner_.start(); }
  // Joins the thread: call before destroying what the callbacks use.
  void stop() {
    spinner_.stop();
    queue_.disable();
    queue_.clear();
  }

 private:
  ros::CallbackQueue queue_;  // declared before the spinner, which holds a pointer to it
  ros::AsyncSpinner spinner_;
};

}  // namespace vins_core
