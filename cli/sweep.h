// hapticsim sweep and sweep-merge (haptics/sweep.h does the work).
#pragma once

namespace hapticsim {

//! hapticsim sweep --grid PATH=VALUES ... [--config FILE] [--set PATH=VALUE ...] --duration S
//!                 --out FILE.csv|FILE.json [--jobs N] [--shard I/N | --shard-from-env]
//!                 [--progress] [--quiet]
int Sweep(int argc, char** argv);
//! hapticsim sweep-merge OUT IN...
int SweepMerge(int argc, char** argv);

}  // namespace hapticsim
