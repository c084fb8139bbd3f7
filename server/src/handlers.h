// Route handlers, one file per resource. Each Add* function puts its routes into the
// router; handlers read their request with haptics::ObjectReader, call the registry
// or the job pool, and answer JSON. Errors are thrown (HttpError, ParamError) and
// answered by the router.
#pragma once

#include <cstdint>

#include "experiments.h"
#include "jobs.h"
#include "router.h"
#include "server_config.h"
#include "status.h"

namespace haptics::server {

//! What handlers work on; owned by the App.
struct Services {
  const ServerConfig& config;
  Experiments& experiments;
  Jobs& jobs;
  const RtLoop& rt;
  const ServerCounters& counters;
  const Router& router;  //!< for the OpenAPI document
  std::int64_t start_ns = 0;
};

//! health, materials, profiles, config/default, metrics, openapi.json, the stream's
//! plain-HTTP answer (426), and static files.
void AddInfoRoutes(Router& router, const Services& s);
//! experiments: create, list, get, patch, delete, start, pause, reset, recording.csv,
//! recording.mcap.
void AddExperimentRoutes(Router& router, const Services& s);
//! memorize jobs, models, stiffness curves.
void AddModelRoutes(Router& router, const Services& s);
//! reproductions of the paper (a job), their results.
void AddReproduceRoutes(Router& router, const Services& s);
//! any job: its view, cancel, its result.
void AddJobRoutes(Router& router, const Services& s);
//! parameter sweeps as jobs.
void AddSweepRoutes(Router& router, const Services& s);

}  // namespace haptics::server
