#!/usr/bin/python3
"""Writes a small CT DICOM series for the reader's tests, from pydicom's real CT slice
(python3-pydicom's CT_small.dcm: its header, with new pixels, geometry and UIDs), so the tests
of series reading run wherever python3-pydicom is installed (deploy/setup.sh installs it).

  make_dicom_series.py OUT_DIR [--oblique] [--skip N] [--duplicate N]

12 slices of 40x32 int16 pixels, value(i, j, k) = (7 i + 13 j + 29 k) % 500 - 200 stored, with
RescaleIntercept -1024; PixelSpacing 0.7 (rows) \\ 0.9 (columns) mm; positions 2.5 mm apart along
the slice normal from (-20, -30, -40) LPS. Slices are named in reverse order of position.
--oblique turns the rows 30 degrees about the patient's superior axis. --skip leaves slice N out,
--duplicate writes slice N twice (for the refusals).
"""
import argparse
import math
import os

import numpy as np
import pydicom
from pydicom.uid import generate_uid

TEMPLATE = "/usr/lib/python3/dist-packages/pydicom/data/test_files/CT_small.dcm"
NX, NY, NZ = 40, 32, 12


def main():
    p = argparse.ArgumentParser()
    p.add_argument("out")
    p.add_argument("--oblique", action="store_true")
    p.add_argument("--skip", type=int, default=-1)
    p.add_argument("--duplicate", type=int, default=-1)
    a = p.parse_args()
    os.makedirs(a.out, exist_ok=True)
    t = math.radians(30 if a.oblique else 0)
    row = np.array([math.cos(t), math.sin(t), 0.0])  # direction of increasing column index
    col = np.array([-math.sin(t), math.cos(t), 0.0])  # direction of increasing row index
    normal = np.cross(row, col)
    origin = np.array([-20.0, -30.0, -40.0])
    series, study, frame = generate_uid(), generate_uid(), generate_uid()
    i = np.arange(NX)[None, :]
    j = np.arange(NY)[:, None]
    for k in range(NZ):
        if k == a.skip:
            continue
        ds = pydicom.dcmread(TEMPLATE)
        ds.Rows, ds.Columns = NY, NX
        ds.PixelSpacing = [0.7, 0.9]  # row spacing (between rows), column spacing
        ds.ImageOrientationPatient = [float(x) for x in list(row) + list(col)]
        pos = origin + 2.5 * k * normal
        ds.ImagePositionPatient = [float(x) for x in pos]
        ds.SliceLocation = float(2.5 * k)
        ds.SliceThickness = 1.0  # deliberately not the spacing: positions decide
        ds.InstanceNumber = k + 1
        ds.RescaleIntercept, ds.RescaleSlope = -1024, 1
        ds.SeriesInstanceUID, ds.StudyInstanceUID, ds.FrameOfReferenceUID = series, study, frame
        ds.SOPInstanceUID = generate_uid()
        ds.file_meta.MediaStorageSOPInstanceUID = ds.SOPInstanceUID
        pixels = ((7 * i + 13 * j + 29 * k) % 500 - 200).astype("<i2")
        ds.PixelData = pixels.tobytes()
        ds.BitsAllocated, ds.BitsStored, ds.HighBit, ds.PixelRepresentation = 16, 16, 15, 1
        for name in ("SmallestImagePixelValue", "LargestImagePixelValue", "WindowCenter",
                     "WindowWidth"):
            if name in ds:
                delattr(ds, name)
        copies = 2 if k == a.duplicate else 1
        for c in range(copies):
            ds.save_as(os.path.join(a.out, f"IM{NZ - k:04d}{'_copy' if c else ''}.dcm"))


main()
