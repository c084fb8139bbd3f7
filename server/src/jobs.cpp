#include "jobs.h"

#include <pthread.h>

#include <algorithm>
#include <cmath>

#include "problem.h"

namespace haptics::server {

using nlohmann::json;

std::string_view JobStateName(JobState s) {
  switch (s) {
    case JobState::kQueued: return "queued";
    case JobState::kRunning: return "running";
    case JobState::kDone: return "done";
    case JobState::kFailed: return "failed";
    case JobState::kCancelled: return "cancelled";
  }
  return "unknown";
}

struct JobContext::Job {
  std::string id;
  JobSpec spec;
  // Guarded by Jobs::mu_.
  JobState state = JobState::kQueued;
  std::string error;
  double progress = 0;
  json result;
  std::atomic<bool> cancel{false};
};

const std::string& JobContext::id() const { return job_.id; }

bool JobContext::cancelled() const { return job_.cancel.load(); }

const std::atomic<bool>& JobContext::cancel_flag() const { return job_.cancel; }

void JobContext::Progress(double fraction, const json& fields) {
  std::lock_guard lock(jobs_.mu_);
  job_.progress = std::clamp(std::isfinite(fraction) ? fraction : 0.0, 0.0, 1.0);
  job_.spec.view.update(fields);
}

Jobs::Jobs(int workers, int max_pending, int max_kept)
    : workers_(workers), max_pending_(max_pending), max_kept_(max_kept) {}

Jobs::~Jobs() { Shutdown(); }

void Jobs::Start() {
  std::lock_guard lock(mu_);
  if (!threads_.empty() || stop_) return;
  for (int i = 0; i < workers_; ++i) threads_.emplace_back([this] { Work(); });
}

void Jobs::Shutdown() {
  {
    std::lock_guard lock(mu_);
    stop_ = true;
    for (auto& [id, j] : jobs_) j->cancel = true;
  }
  wake_.notify_all();
  for (auto& t : threads_) {
    if (t.joinable()) t.join();
  }
  threads_.clear();
}

json Jobs::ViewOf(const Job& j) {
  json out = {{"id", j.id}, {"kind", j.spec.kind}, {"state", JobStateName(j.state)},
              {"progress", j.state == JobState::kDone ? 1.0 : j.progress}};
  out.update(j.spec.view);
  if (!j.error.empty()) out["error"] = j.error;
  if (j.state == JobState::kDone) {
    out.update(j.spec.done_view);
    if (!j.result.is_null()) out["result"] = "/api/v1/jobs/" + j.id + "/result";
  }
  return out;
}

json Jobs::Submit(JobSpec spec) {
  std::lock_guard lock(mu_);
  int pending = 0;
  for (const auto& [id, j] : jobs_) pending += j->state == JobState::kQueued || j->state == JobState::kRunning;
  if (pending >= max_pending_) {
    throw HttpError(429, "busy", "at most " + std::to_string(max_pending_) + " jobs wait or run at once");
  }
  auto job = std::make_shared<Job>();
  job->id = "job-" + std::to_string(next_++);
  job->spec = std::move(spec);
  jobs_[job->id] = job;
  queue_.push_back(job);
  wake_.notify_one();
  return ViewOf(*job);
}

json Jobs::View(const std::string& id) {
  std::lock_guard lock(mu_);
  const auto it = jobs_.find(id);
  if (it == jobs_.end()) throw HttpError(404, "not-found", "no job \"" + id + "\"", "id");
  return ViewOf(*it->second);
}

json Jobs::Result(const std::string& id) {
  std::lock_guard lock(mu_);
  const auto it = jobs_.find(id);
  if (it == jobs_.end()) throw HttpError(404, "not-found", "no job \"" + id + "\"", "id");
  const Job& j = *it->second;
  if (j.state == JobState::kQueued || j.state == JobState::kRunning) {
    throw HttpError(409, "not-finished", "job \"" + id + "\" is " + std::string(JobStateName(j.state)), "id");
  }
  if (j.result.is_null()) throw HttpError(404, "no-result", "job \"" + id + "\" has no result", "id");
  return j.result;
}

json Jobs::Cancel(const std::string& id) {
  std::lock_guard lock(mu_);
  const auto it = jobs_.find(id);
  if (it == jobs_.end()) throw HttpError(404, "not-found", "no job \"" + id + "\"", "id");
  Job& j = *it->second;
  j.cancel = true;
  if (j.state == JobState::kQueued) {  // never started: finished now
    j.state = JobState::kCancelled;
    std::erase(queue_, it->second);
    j.spec.run = nullptr;  // what it captured (a recording's copy) is no longer needed
    finished_.push_back(j.id);
    PruneLocked();
  }
  return ViewOf(j);
}

std::size_t Jobs::size() {
  std::lock_guard lock(mu_);
  return jobs_.size();
}

void Jobs::PruneLocked() {
  while (static_cast<int>(finished_.size()) > max_kept_) {
    jobs_.erase(finished_.front());
    finished_.pop_front();
  }
}

void Jobs::Work() {
  pthread_setname_np(pthread_self(), "haptics-job");
  for (;;) {
    std::shared_ptr<Job> job;
    {
      std::unique_lock lock(mu_);
      wake_.wait(lock, [this] { return stop_ || !queue_.empty(); });
      if (stop_) return;
      job = queue_.front();
      queue_.pop_front();
      job->state = JobState::kRunning;
    }
    Run(*job);
  }
}

void Jobs::Run(Job& job) {
  JobState end = JobState::kDone;
  std::string error;
  json result;
  try {
    JobContext context(*this, job);
    result = job.spec.run(context);
    if (job.cancel.load()) end = JobState::kCancelled;
  } catch (const std::exception& e) {
    // A job may stop by throwing once cancelled (a computation with no cancel flag of its own).
    end = job.cancel.load() ? JobState::kCancelled : JobState::kFailed;
    if (end == JobState::kFailed) error = e.what();
  }
  std::lock_guard lock(mu_);
  job.state = end;
  job.error = std::move(error);
  if (end == JobState::kDone) job.result = std::move(result);
  job.spec.run = nullptr;  // what it captured is no longer needed
  finished_.push_back(job.id);
  PruneLocked();
}

}  // namespace haptics::server
