#include "handlers.h"
#include "problem.h"

namespace haptics::server {

void AddJobRoutes(Router& router, const Services& s) {
  Jobs& jobs = s.jobs;
  router.Add({"GET", "/api/v1/jobs/{id}", "A job (memorize, sweep) and its progress",
              [&jobs](RouteContext& c) { return JsonResponse(jobs.View(c.id)); }});
  router.Add({"DELETE", "/api/v1/jobs/{id}", "Cancel a job (a finished one stays as it is)",
              [&jobs](RouteContext& c) { return JsonResponse(jobs.Cancel(c.id)); }});
  router.Add({"GET", "/api/v1/jobs/{id}/result", "A done job's result (a sweep's rows)",
              [&jobs](RouteContext& c) { return JsonResponse(jobs.Result(c.id)); }});
}

}  // namespace haptics::server
