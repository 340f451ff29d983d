#include "common/volume/io.h"

#include <filesystem>
#include <new>

#include "common/util/check.h"
#include "common/util/strings.h"
#include "common/volume/dicom_series.h"
#include "common/volume/metaimage_io.h"
#include "common/volume/nifti_io.h"
#include "common/volume/nrrd_io.h"
#include "common/volume/orientation.h"
#include "common/volume/raw_io.h"
#include "common/volume/slice_stack.h"

namespace zc::volume {
namespace {

namespace fs = std::filesystem;

// A file that carries its own orientation does not take one from the command line.
void RefuseOrientationFlag(const RawOptions& raw, const std::string& path, const char* kind) {
  if (raw.orientation)
    throw Error("--orientation applies to raw files and slice stacks; '" + path + "' is a " + kind +
                " and carries its own orientation");
}

// An .img with its .hdr beside it (else an .img may be a raw file with a sidecar).
bool IsAnalyzeImage(const std::string& path) {
  const std::string lower = ToLower(path);
  const size_t cut = EndsWith(lower, ".img") ? 4 : (EndsWith(lower, ".img.gz") ? 7 : 0);
  if (cut == 0) return false;
  const std::string stem = path.substr(0, path.size() - cut);
  std::error_code ec;
  for (const char* ext : {".hdr", ".HDR", ".hdr.gz"})
    if (fs::is_regular_file(stem + ext, ec)) return true;
  return false;
}

void RefuseVolumeIndex(const RawOptions& raw, const std::string& path) {
  if (raw.volume_index != 0)
    throw Error("--volume-index " + std::to_string(raw.volume_index) + ": '" + path +
                "' holds a single volume (index 0)");
}

Volume ReadByKind(const std::string& path, const RawOptions& raw) {
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  if (ec || !fs::exists(st)) throw Error("cannot open '" + path + "': no such file or directory");
  if (fs::is_directory(st)) {
    if (IsDicomDirectory(path)) {
      RefuseOrientationFlag(raw, path, "DICOM series");
      RefuseVolumeIndex(raw, path);
      return ReadDicomSeries(path);
    }
    if (ListSliceFiles(path).empty())
      throw Error("directory '" + path +
                  "' contains no volume: no DICOM files (.dcm or a DICM preamble) and no "
                  ".tif, .tiff or .png slices");
    RefuseVolumeIndex(raw, path);
    Volume v = ReadSliceStack(path, raw.spacing);
    if (raw.orientation)
      SetOrientation(v, AffineFromLetters(*raw.orientation, v.spacing, "--orientation"),
                     OrientationSource::kFlag);
    return v;
  }
  const std::string lower = ToLower(path);
  if (EndsWith(lower, ".nii") || EndsWith(lower, ".nii.gz") || EndsWith(lower, ".hdr") ||
      EndsWith(lower, ".hdr.gz") || IsAnalyzeImage(path)) {
    RefuseOrientationFlag(raw, path, "NIfTI/Analyze file");
    return ReadNifti(path, raw.volume_index);
  }
  if (EndsWith(lower, ".nrrd") || EndsWith(lower, ".nhdr")) {
    RefuseOrientationFlag(raw, path, "NRRD file");
    return ReadNrrd(path, raw.volume_index);
  }
  if (EndsWith(lower, ".mha") || EndsWith(lower, ".mhd")) {
    RefuseOrientationFlag(raw, path, "MetaImage file");
    return ReadMetaImage(path, raw.volume_index);
  }
  if (EndsWith(lower, ".dcm")) {
    RefuseOrientationFlag(raw, path, "DICOM file");
    RefuseVolumeIndex(raw, path);
    return ReadDicomSeries(path);
  }
  if (EndsWith(lower, ".zcv"))
    throw Error("'" + path + "' is a compressed ZeroCast volume, not an input volume");
  if (EndsWith(lower, ".png") || EndsWith(lower, ".tif") || EndsWith(lower, ".tiff"))
    throw Error("'" + path + "' is a single 2-D image; pass the directory of slices instead");
  if (!EndsWith(lower, ".raw") && !raw.dims && !raw.type && !FindRawSidecar(path)) {
    const std::string ext = fs::path(path).extension().string();
    throw Error("unknown volume format '" +
                (ext.empty() ? fs::path(path).filename().string() : ext) + "' of '" + path +
                "' (supported: " + SupportedInputFormats() + ")");
  }
  RefuseVolumeIndex(raw, path);
  Volume v = ReadRaw(path, raw);
  if (raw.orientation) {
    if (v.has_orientation)
      throw Error("--orientation: raw volume '" + path +
                  "' already has an orientation from its sidecar");
    SetOrientation(v, AffineFromLetters(*raw.orientation, v.spacing, "--orientation"),
                   OrientationSource::kFlag);
  }
  return v;
}

}  // namespace

Volume ReadVolume(const std::string& path, const RawOptions& raw) {
  Volume v;
  try {
    v = ReadByKind(path, raw);
  } catch (const std::bad_alloc&) {
    throw Error("out of memory reading '" + path + "'");
  } catch (const std::length_error&) {
    throw Error("out of memory reading '" + path + "'");
  }
  CheckConsistent(v);
  CheckFinite(v);
  return v;
}

const char* SupportedInputFormats() {
  return ".nii, .nii.gz, .hdr/.img (NIfTI-1, NIfTI-2, Analyze), .nrrd, .nhdr, .mha, .mhd, "
         ".raw (with --dims/--type or a .json sidecar), .dcm, or a directory of DICOM files or "
         "TIFF/PNG slices";
}

void WriteVolume(const Volume& v, const std::string& path) {
  const std::string lower = ToLower(path);
  if (EndsWith(lower, ".raw")) return WriteRaw(v, path);
  if (EndsWith(lower, ".nrrd")) return WriteNrrd(v, path);
  if (EndsWith(lower, ".nii") || EndsWith(lower, ".nii.gz")) return WriteNifti(v, path);
  throw Error("cannot write '" + path +
              "': unknown volume extension (use .raw, .nrrd, .nii or "
              ".nii.gz)");
}

}  // namespace zc::volume
