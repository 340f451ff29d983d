#include "common/volume/io.h"

#include <filesystem>
#include <new>

#include "common/util/check.h"
#include "common/util/strings.h"
#include "common/volume/dicom_series.h"
#include "common/volume/nifti_io.h"
#include "common/volume/nrrd_io.h"
#include "common/volume/raw_io.h"
#include "common/volume/slice_stack.h"

namespace zc::volume {
namespace {

namespace fs = std::filesystem;

Volume ReadByKind(const std::string& path, const RawOptions& raw) {
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  if (ec || !fs::exists(st)) throw Error("cannot open '" + path + "': no such file or directory");
  if (fs::is_directory(st)) {
    if (IsDicomDirectory(path)) return ReadDicomSeries(path);
    if (ListSliceFiles(path).empty())
      throw Error("directory '" + path +
                  "' contains no volume: no DICOM files (.dcm or a DICM preamble) and no "
                  ".tif, .tiff or .png slices");
    return ReadSliceStack(path, raw.spacing);
  }
  const std::string lower = ToLower(path);
  if (EndsWith(lower, ".nii") || EndsWith(lower, ".nii.gz")) return ReadNifti(path);
  if (EndsWith(lower, ".nrrd") || EndsWith(lower, ".nhdr")) return ReadNrrd(path);
  if (EndsWith(lower, ".dcm")) return ReadDicomSeries(path);
  if (EndsWith(lower, ".zcv"))
    throw Error("'" + path + "' is a compressed ZeroCast volume, not an input volume");
  if (EndsWith(lower, ".png") || EndsWith(lower, ".tif") || EndsWith(lower, ".tiff"))
    throw Error("'" + path + "' is a single 2-D image; pass the directory of slices instead");
  return ReadRaw(path, raw);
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
