// The model blob's contents (DESIGN §5) from a trained manifold, for the firmware's host writer
// (firmware/host/blob_writer.h): images, kernel weights (also stored as the training embedding, so
// the manifold search runs where y lives), poses, the rig, the whole skeleton with the active
// joints flagged, the aligned eigenvalues and the training metadata.
#pragma once

#include <cstdint>
#include <string>

#include "blob_writer.h"
#include "mocap/blob.h"
#include "mocap/estimator.h"
#include "mocap/offline/align.h"
#include "mocap/offline/training_set.h"
#include "mocap/sim/body.h"
#include "mocap/sim/body_shape.h"
#include "mocap/sim/rig.h"

namespace mocap::offline {

/// Pose encoding is the 6-D form (kPoseEncodingRot6d). The set's crops and parts (with masks)
/// go into the rig and parts sections. `trained` null: a blob without the aligned manifold (d = 0,
/// mu 0), which serves the image methods only. Throws BlobWriteError on a name too long.
BlobContents make_blob_contents(const TrainingSet& set, const sim::Rig& rig, const sim::Body& body,
                                const TrainedManifold* trained, int32_t k, int32_t k_out, double reg,
                                const std::string& protocol, uint64_t seed, const std::string& tool_version,
                                EstimateMethod default_method = EstimateMethod::kOutOfSample);

/// Records `shape` in the metadata (every factor; the shipped body's are written as 1).
void set_blob_body_shape(BlobMetadata& metadata, const sim::BodyShape& shape);

/// The body a blob was trained for; zeros (a blob older than version 5) are the shipped body.
sim::BodyShape blob_body_shape(const BlobMetadata& metadata);

/// A blob's preprocessing (its fixed crops and bit order, empty where it has none; its root band
/// and cameras when it has a root): what a test set for the blob must be rendered with.
RenderSetOptions blob_preprocessing(const ModelView& model);

/// The cameras stored in a blob (its rig section) as a simulator rig, for rendering test sets
/// with the rig the blob was trained for. `source_path` names the blob in the rig's messages.
sim::Rig rig_from_blob(const BlobView& blob, const std::string& source_path);

/// Maps the blob file `path` into `file` and validates it (open_blob). Throws mocap::sim::Error
/// "PATH: status" when it cannot be read or is not a valid blob. The view points into `file`.
BlobView open_blob_file(const std::string& path, MappedFile& file);

}  // namespace mocap::offline
