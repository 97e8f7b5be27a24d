// compasscal: `compasscal apply` -- a run's correction written back into
// the cruise's raw PD0 files: corrected copies, a cruise.yaml that runs
// them, and the correction in LDEO_IX's and LADCPproc's terms
// (docs/design.md §9).
#pragma once

#include <string>
#include <vector>

#include "compasscal/app/cruise_config.h"
#include "compasscal/report/output_tables.h"

namespace compasscal {

struct ApplyOptions {
  std::string from_folder;   ///< the run's output folder (stations.csv, ...)
  std::string out_folder;    ///< where the corrected files go; must not be
                             ///< the folder of any input file
  bool model_given = false;  ///< false: the run's recommended model
                             ///< (recommendedModel; per station its
                             ///< best_model where stations.csv has one)
  CorrectionModel model = CorrectionModel::kHardIron;

  /// Set the model by name: "recommended" (model_given false) or any name
  /// parseCorrectionModel accepts.  Throws ConfigError naming every valid
  /// name when it is none of them.
  void setModel(const std::string& name);
};

/// One corrected PD0 file.
struct AppliedFile {
  int station = 0;
  std::string head;          ///< "down" or "up"
  std::string input, output; ///< paths
  std::string model;         ///< model name, or "none" (copied unchanged)
  std::size_t ensembles = 0, patched = 0, velocity_pairs_turned = 0, bottom_track_turned = 0;
  double mean_abs_correction_deg = 0;  ///< mean |new - old heading|
  /// A head referred to the other: the mounting azimuth used and whose it is
  /// ("mounting -94.99 +- 0.22 deg, the dual-head fit's"); "" otherwise.
  std::string mounting;
};

struct ApplyReport {
  std::string model;                   ///< the model applied (cruise-wide choice)
  std::vector<AppliedFile> files;
  std::vector<std::string> warnings;   ///< e.g. a station without a fit: copied unchanged
  std::string cruise_yaml;             ///< out_folder/cruise.yaml
  std::string corrections_csv;         ///< out_folder/corrections.csv
};

/// Apply the correction to every station's PD0 file(s) of `config` (format
/// pd0).  The processed head (inputs.ladcp.head; down for both) gets
/// theta' = theta + C(theta) from its station's model, theta the measured
/// magnetic heading (recorded minus EB); the other head of a dual-head
/// station gets the corrected heading of the processed head at the same time
/// (nearest ensemble within 2 s) plus the mounting azimuth of the two
/// compasses: the dual-head fit's (stations.csv mounting_deg) where the run
/// fitted one, else the mean up - down heading of the pairs
/// (up_minus_down_heading_deg, what a run with up_compass: down referred
/// the up head with; the circular mean of the pairs here when absent),
/// AppliedFile::mounting saying which; its ensembles without a partner are
/// left as recorded.  Files are patched by patchPd0Headings.  Writes
/// out_folder/ladcp/<file name>, out_folder/cruise.yaml (the same config
/// with these files, absolute paths to the unchanged inputs, no truth, output
/// folder out_folder/out) and out_folder/corrections.csv.  Throws, before
/// writing anything, ConfigError for a config that is not pd0, an
/// out_folder that is an input folder, a config that is itself apply's
/// output (its comment, or apply's corrections.csv beside it or beside its
/// PD0 files' folder) or a run of apply's corrected copy (cruise
/// NAME_corrected); std::runtime_error for a station whose cast start in
/// stations.csv lies more than a day from its PD0 file's first ensemble, and
/// for a stations.csv cell apply reads that is not empty and not a finite
/// number (angles within +-360 deg) or a best_model that is no model,
/// naming the file, the station, the column and the value; and naming the
/// file on I/O problems.  A run of another cruise name is a warning.
ApplyReport applyCorrection(const CruiseConfig& config, const ApplyOptions& options);

}  // namespace compasscal
