// Jobs: long computations (memorizing a network, a parameter sweep) off the I/O thread.
//
// A job is a small state machine,
//   queued → running → done | failed | cancelled,   queued → cancelled,
// run by a fixed pool of `workers` threads (started with the server, joined at
// shutdown), so a job never costs a thread. At most `max_pending` jobs wait or run at
// once (429 beyond); finished jobs are kept for `GET /jobs/{id}` up to `max_kept`,
// the oldest dropped first, each with its result.
//
// What a job does is its JobSpec's `run`, called on a worker with a JobContext: it
// reports progress (a fraction and fields for the view) and polls cancelled(),
// returning early when it turns true. Its return value is the job's result, served at
// GET /jobs/{id}/result once done (the view then links it as "result").
#pragma once

#include <atomic>
#include <condition_variable>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

namespace haptics::server {

enum class JobState { kQueued, kRunning, kDone, kFailed, kCancelled };
std::string_view JobStateName(JobState s);

class Jobs;

//! A running job's view of itself.
class JobContext {
 public:
  //! The job's id ("job-7").
  const std::string& id() const;
  //! True once the job is cancelled (DELETE, shutdown): return soon.
  bool cancelled() const;
  //! The flag cancelled() reads, for loops that take one.
  const std::atomic<bool>& cancel_flag() const;
  //! Sets the progress in [0, 1] and merges `fields` into the job's view.
  void Progress(double fraction, const nlohmann::json& fields = nlohmann::json::object());

 private:
  friend class Jobs;
  struct Job;
  JobContext(Jobs& jobs, Job& job) : jobs_(jobs), job_(job) {}
  Jobs& jobs_;
  Job& job_;
};

struct JobSpec {
  std::string kind;  //!< "memorize", "sweep", ...
  //! The view's fields beside id, kind, state and progress: fixed ones and the initial
  //! values of those Progress updates.
  nlohmann::json view = nlohmann::json::object();
  //! Fields the view gains when the job is done (a link to what it made).
  nlohmann::json done_view = nlohmann::json::object();
  //! The work, on a worker thread; its result is kept with the job (null: none).
  std::function<nlohmann::json(JobContext&)> run;
};

class Jobs {
 public:
  Jobs(int workers, int max_pending, int max_kept);
  ~Jobs();
  Jobs(const Jobs&) = delete;
  Jobs& operator=(const Jobs&) = delete;

  void Start();     //!< starts the worker threads
  void Shutdown();  //!< cancels every job and joins the workers (idempotent)

  //! Queues a job; its view. HttpError 429 when `max_pending` are already waiting or running.
  nlohmann::json Submit(JobSpec spec);
  nlohmann::json View(const std::string& id);    //!< 404 when unknown
  nlohmann::json Cancel(const std::string& id);  //!< 404 when unknown; a finished job stays as it is
  //! The result of a done job: 404 when unknown or it has none, 409 while not done.
  nlohmann::json Result(const std::string& id);
  //! Jobs known (kept finished ones included) and worker threads alive.
  std::size_t size();
  std::size_t threads() const { return threads_.size(); }

 private:
  friend class JobContext;
  using Job = JobContext::Job;
  void Work();
  void Run(Job& job);
  void PruneLocked();
  static nlohmann::json ViewOf(const Job& job);

  const int workers_, max_pending_, max_kept_;
  std::mutex mu_;
  std::condition_variable wake_;
  std::map<std::string, std::shared_ptr<Job>> jobs_;
  std::deque<std::shared_ptr<Job>> queue_;
  std::deque<std::string> finished_;  //!< ids, oldest first
  long long next_ = 1;
  bool stop_ = false;
  std::vector<std::thread> threads_;
};

}  // namespace haptics::server
