#pragma once
// The .bpm model file: a versioned little-endian binary format.
//
//   header (32 bytes): magic "BPMODEL\0", u32 format version, u32 reserved (0),
//                      u64 payload size, u64 FNV-1a 64 checksum of the payload
//   payload: sections {u32 tag, u64 length, bytes}: INFO, CONF, MESH, SAMP,
//            PPFT, VIEW, SYMM, GRSP (all required), NSYM (near-symmetries;
//            optional: computed on reading a file without it); unknown tags
//            are skipped.
//
// Readers check the header, the checksum and then every count and index
// against the bytes that remain, so a corrupt or foreign file is refused with a
// message, never read out of bounds. TrainConfig::threads and
// PartModel::train_seconds are not stored: the same training gives the same bytes.
#include <cstdint>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "model/grasps.hpp"
#include "model/part_model.hpp"

namespace binpick::io {

inline constexpr std::uint32_t kModelFormatVersion = 1;
inline constexpr std::size_t kModelHeaderBytes = 32;

std::string SerializeModel(const PartModel& model);
// Throws InputError(source, ...): "not a binpick model file", "truncated
// (expected N bytes, found M)", "checksum mismatch (file corrupt)", "model
// format version V, this binpick reads version 1 — retrain with `binpick train`".
PartModel ParseModel(std::string_view bytes, const std::string& source);

// Atomic (WriteFileAtomic).
void WriteModel(const std::string& path, const PartModel& model);
PartModel ReadModel(const std::string& path);

// FNV-1a 64-bit hash.
std::uint64_t Fnv1a64(std::string_view bytes);

// The part's entry of a BOP models_info.json: diameter, min_x/y/z, size_x/y/z,
// symmetries_discrete (row-major 4x4, mm) and symmetries_continuous (axis, offset).
nlohmann::json ModelsInfoEntry(const PartModel& model);

// A grasp file (the JSON of model/grasps.hpp, ParseGraspsJson).
Grasps ReadGraspsFile(const std::string& path);

}  // namespace binpick::io
