"""The logic of the public OCID loaders, re-implemented with numpy and OpenCV for the tests.

Reference (read, not copied): NVlabs/UnseenObjectClustering, lib/datasets/ocid_object.py,
class OCIDObject (the loader UCN and later unseen-object segmentation work evaluate OCID with):

  list_dataset()   every path matching '**/*seq*' below the root, then sorted(seq/'rgb'/*.png)
  __getitem__()    rgb: cv2.imread (BGR);
                   labels: filename.replace('rgb', 'label'), read as an indexed PNG;
                           1 -> 0 ("mask table as background"), and when 'table' is in the
                           label file's path also 2 -> 0; then process_label();
                   depth: filename.replace('rgb', 'pcd').replace('png', 'pcd') loaded with
                          python-pcl (pcl.load: PointXYZ), NaN -> 0, reshaped to (480, 640, 3)
  process_label()  np.unique of the labels mapped to 0..K-1 in increasing order

Substitutions (the only ones): PIL's Image.open(...) -> cv2.imread(IMREAD_UNCHANGED) (the same
values for a 16-bit grey PNG), pcl.load -> a minimal PCD reader below (x, y, z of a binary
PCD), torch tensors -> numpy arrays. Nothing here imports the gtbuild package.

UOIS-Net (chrisdxie/uois, src/data_loader.py, Tabletop_Object_Dataset.process_depth) reads
depth PNGs as millimetres: depth / 1000.
"""

from pathlib import Path

import cv2
import numpy as np

HEIGHT, WIDTH = 480, 640  # OCIDObject: self._height, self._width


def list_dataset(root):
    seqs = list(Path(root).glob("**/*seq*"))
    image_paths = []
    for seq in seqs:
        image_paths += sorted(list((seq / "rgb").glob("*.png")))
    return image_paths


def process_label(foreground_labels):
    unique = np.unique(foreground_labels)
    mapped = foreground_labels.copy()
    for k in range(unique.shape[0]):
        mapped[foreground_labels == unique[k]] = k
    return mapped


def load_pcd_xyz(path):
    """x, y, z of every point of a binary PCD, as pcl.load(...).to_array() gives them (N x 3 float32)."""
    data = Path(path).read_bytes()
    fields, sizes, count, pos = None, None, None, 0
    while True:
        end = data.index(b"\n", pos)
        words = data[pos:end].decode("ascii").split()
        pos = end + 1
        if not words or words[0].startswith("#"):
            continue
        if words[0] == "FIELDS":
            fields = words[1:]
        elif words[0] == "SIZE":
            sizes = [int(w) for w in words[1:]]
        elif words[0] == "POINTS":
            count = int(words[1])
        elif words[0] == "DATA":
            assert words[1] == "binary", words
            break
    offsets = np.cumsum([0] + sizes)
    step = int(offsets[-1])
    body = np.frombuffer(data, dtype=np.uint8, count=count * step, offset=pos).reshape(count, step)
    xyz = np.empty((count, 3), dtype=np.float32)
    for i, name in enumerate(("x", "y", "z")):
        k = fields.index(name)
        xyz[:, i] = body[:, offsets[k]:offsets[k] + 4].copy().view("<f4")[:, 0]
    return xyz


def get_item(filename):
    """OCIDObject.__getitem__ for one rgb path: (bgr image, processed labels, xyz image)."""
    filename = str(filename)
    im = cv2.imread(filename)
    labels_filename = filename.replace("rgb", "label")
    foreground_labels = cv2.imread(labels_filename, cv2.IMREAD_UNCHANGED)
    foreground_labels[foreground_labels == 1] = 0
    if "table" in labels_filename:
        foreground_labels[foreground_labels == 2] = 0
    foreground_labels = process_label(foreground_labels)
    pcd_filename = filename.replace("rgb", "pcd").replace("png", "pcd")
    pcloud = load_pcd_xyz(pcd_filename)
    pcloud[np.isnan(pcloud)] = 0
    xyz_img = pcloud.reshape((HEIGHT, WIDTH, 3))
    return im, foreground_labels, xyz_img


def uois_depth(depth_filename):
    """UOIS-Net's reading of a depth PNG: millimetres -> metres."""
    depth_img = cv2.imread(str(depth_filename), cv2.IMREAD_ANYDEPTH)
    return (depth_img / 1000.0).astype(np.float32)
