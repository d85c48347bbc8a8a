"""The gtbuild corpus loader: sequences, frames and a torch-style dataset (numpy + OpenCV only).

Where each array comes from (OUT = the build's output directory, DATA = the dataset it was built from):

  labels   OUT/<seq>/labels/<stem>.png                       uint16, gtbuild's label encoding
  rgb      OUT/<seq>/rgb/<stem>.png (--layout ocid), else DATA/<seq>/rgb/<stem>.png|.jpg; RGB order
  depth    OUT/<seq>/depth/<stem>.png x 0.001 (--layout ocid: the depth the labels were computed
           from, in mm), else DATA/<seq>/filtered/<stem>.png or depth/<stem>.png x depth_scale
           (sequences built from raw/ bursts or PCD files need --layout ocid)
  points   OUT/<seq>/pcd/<stem>.pcd (--layout ocid), else depth back-projected with the intrinsics
  camera   OUT/<seq>/stats.json "camera"
  objects  OUT/<seq>/stats.json "objects" and "frame_stats" (pixels per label)
  amodal   OUT/<seq>/coco.json "amodal_segmentation" and "occlusion_rate" (Output.Coco, on by default)
"""

import json
import os

import cv2
import numpy as np

__all__ = ["Camera", "Corpus", "Frame", "FrameDataset", "Sequence", "decode_rle", "read_pcd"]


# ---------------------------------------------------------------- file formats


def _read_png(path, flags=cv2.IMREAD_UNCHANGED):
    img = cv2.imread(path, flags)
    if img is None:
        raise OSError(f"{path}: cannot read the image")
    return img


def decode_rle(rle):
    """A COCO RLE mask ({"size": [h, w], "counts": str or list}) as an (h, w) bool array.

    The compressed "counts" string is decoded as pycocotools' rleFrString does (5-bit groups,
    48 + group, 0x20 = more groups follow, 0x10 of the last group = sign; from the third count
    on a difference to the count two places before); the runs alternate 0s and 1s in
    column-major order, starting with 0s.
    """
    h, w = (int(x) for x in rle["size"])
    counts = rle["counts"]
    if isinstance(counts, str):
        s = counts.encode("ascii")
        counts = []
        p = 0
        while p < len(s):
            x = 0
            k = 0
            more = True
            while more:
                c = s[p] - 48
                x |= (c & 0x1F) << (5 * k)
                more = bool(c & 0x20)
                p += 1
                k += 1
                if not more and (c & 0x10):
                    x |= -1 << (5 * k)
            if len(counts) > 2:
                x += counts[-2]
            counts.append(x)
    flat = np.zeros(h * w, dtype=bool)
    pos = 0
    value = False
    for n in counts:
        if n < 0 or pos + n > h * w:
            raise ValueError("RLE counts do not fit the mask size")
        if value:
            flat[pos:pos + n] = True
        pos += n
        value = not value
    if pos != h * w:
        raise ValueError(f"RLE counts cover {pos} of {h * w} pixels")
    return flat.reshape(w, h).T


def read_pcd(path):
    """An organized PCD (ascii or binary; fields x y z, optionally rgb/rgba) as
    (points (h, w, 3) float32 with NaN where undefined, colours (h, w, 3) uint8 RGB or None)."""
    with open(path, "rb") as f:
        data = f.read()
    header = {}
    pos = 0
    while True:
        end = data.index(b"\n", pos)
        line = data[pos:end].decode("ascii").strip()
        pos = end + 1
        if not line or line.startswith("#"):
            continue
        key, _, value = line.partition(" ")
        header[key.upper()] = value.split()
        if key.upper() == "DATA":
            break
    fields = header["FIELDS"]
    sizes = [int(x) for x in header["SIZE"]]
    types = header["TYPE"]
    counts = [int(x) for x in header.get("COUNT", ["1"] * len(fields))]
    width, height = int(header["WIDTH"][0]), int(header["HEIGHT"][0])
    n = width * height
    kind = header["DATA"][0]
    codes = {("F", 4): "<f4", ("F", 8): "<f8", ("U", 1): "u1", ("U", 2): "<u2", ("U", 4): "<u4",
             ("I", 1): "i1", ("I", 2): "<i2", ("I", 4): "<i4"}
    dtype = np.dtype([(f if c == 1 else f, codes[(t, s)], (c,) if c > 1 else ())
                      for f, s, t, c in zip(fields, sizes, types, counts)])
    if kind == "binary":
        cloud = np.frombuffer(data, dtype=dtype, count=n, offset=pos)
    elif kind == "ascii":
        rows = np.loadtxt(data[pos:].decode("ascii").splitlines(), dtype=np.float64, ndmin=2)
        cloud = np.zeros(n, dtype=dtype)
        col = 0
        for f, c in zip(fields, counts):
            cloud[f] = rows[:, col] if c == 1 else rows[:, col:col + c]
            col += c
    else:
        raise ValueError(f"{path}: DATA {kind} is not supported (write binary or ascii)")
    points = np.stack([cloud["x"], cloud["y"], cloud["z"]], axis=-1).astype(np.float32).reshape(height, width, 3)
    colours = None
    for name in ("rgba", "rgb"):
        if name in fields:
            packed = np.ascontiguousarray(cloud[name]).view(np.uint32).reshape(height, width)
            colours = np.stack([(packed >> 16) & 255, (packed >> 8) & 255, packed & 255], axis=-1).astype(np.uint8)
            break
    return points, colours


def _back_project(depth, camera):
    """x = (u - cx) z / fx, y = (v - cy) z / fy in float64, rounded to float32 (as gtbuild's clouds)."""
    h, w = depth.shape
    u = np.arange(w, dtype=np.float64)[None, :]
    v = np.arange(h, dtype=np.float64)[:, None]
    z = depth.astype(np.float64)
    x = ((u - camera.cx) * z / camera.fx).astype(np.float32)
    y = ((v - camera.cy) * z / camera.fy).astype(np.float32)
    points = np.stack([x, y, depth.astype(np.float32)], axis=-1)
    points[depth <= 0] = np.nan
    return points


# ---------------------------------------------------------------- corpus


class Camera:
    """Pinhole intrinsics of a sequence (stats.json "camera")."""

    def __init__(self, fx, fy, cx, cy, depth_scale):
        self.fx, self.fy, self.cx, self.cy, self.depth_scale = float(fx), float(fy), float(cx), float(cy), float(depth_scale)

    @property
    def K(self):
        """The 3x3 camera matrix."""
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    def __repr__(self):
        return f"Camera(fx={self.fx}, fy={self.fy}, cx={self.cx}, cy={self.cy}, depth_scale={self.depth_scale})"


class Frame:
    """One frame k of a sequence. Arrays are read when first asked for (and not kept)."""

    def __init__(self, sequence, position):
        self.sequence = sequence
        self.position = position  # 0-based
        self._stats = sequence._frame_stats[position]
        self.stem = self._stats["stem"]
        self.index = int(self._stats["index"])  # k, 1-based
        self.depth_source = self._stats["depth_source"]

    def __repr__(self):
        return f"Frame({self.sequence.id!r}, {self.stem!r}, k={self.index})"

    def _out(self, *parts):
        return os.path.join(self.sequence.dir, *parts)

    @property
    def labels(self):
        """(h, w) uint16: 0 none, 1 background, k >= 2 the object placed before frame k."""
        return _read_png(self._out("labels", self.stem + ".png"))

    @property
    def rgb(self):
        """(h, w, 3) uint8 in RGB order, or None when the sequence has no colour."""
        path = self._out("rgb", self.stem + ".png")
        if not os.path.exists(path):
            path = None
            data = self.sequence._data_dir()
            if data:
                for ext in (".png", ".jpg", ".jpeg", ".PNG", ".JPG", ".JPEG"):
                    p = os.path.join(data, "rgb", self.stem + ext)
                    if os.path.exists(p):
                        path = p
                        break
        if path is None:
            return None
        return cv2.cvtColor(_read_png(path, cv2.IMREAD_COLOR), cv2.COLOR_BGR2RGB)

    @property
    def depth(self):
        """(h, w) float32 in metres, 0 where undefined: the depth the labels were computed from."""
        path = self._out("depth", self.stem + ".png")
        if os.path.exists(path):
            return (_read_png(path).astype(np.float64) * 0.001).astype(np.float32)
        data = self.sequence._data_dir()
        sub = {"filtered": "filtered", "depth": "depth"}.get(self.depth_source)
        if data is None or sub is None:
            raise LookupError(
                f"{self.sequence.id}/{self.stem}: no depth in the output (build with --layout ocid)"
                + ("" if sub else f"; its labels were computed from {self.depth_source} input, which this loader does not read")
                + ("" if data else "; and the dataset directory is unknown (Corpus(..., dataset=DIR))"))
        raw = _read_png(os.path.join(data, sub, self.stem + ".png"))
        return (raw.astype(np.float64) * self.sequence.camera.depth_scale).astype(np.float32)

    @property
    def points(self):
        """(h, w, 3) float32 camera coordinates [m] (x right, y down, z forward), NaN where undefined."""
        path = self._out("pcd", self.stem + ".pcd")
        if os.path.exists(path):
            return read_pcd(path)[0]
        return _back_project(self.depth, self.sequence.camera)

    @property
    def intrinsics(self):
        return self.sequence.camera.K

    @property
    def object_labels(self):
        """uint16 labels (>= 2) of the objects present in this frame's labels, increasing."""
        per = self._stats["pixels_per_label"]
        return np.array(sorted(int(l) for l in per if int(l) >= 2), dtype=np.uint16)

    @property
    def object_pixels(self):
        """int64 pixel count of each of object_labels."""
        per = self._stats["pixels_per_label"]
        return np.array([per[str(int(l))] for l in self.object_labels], dtype=np.int64)

    @property
    def object_classes(self):
        """The class name of each of object_labels (set_class edits; "object" without one)."""
        return [self.sequence.class_of(int(l)) for l in self.object_labels]

    @property
    def amodal(self):
        """{label: (h, w) bool amodal mask} of the objects of this frame (from coco.json)."""
        return {label: decode_rle(a["amodal_segmentation"])
                for label, a in self.sequence._annotations(self.index).items() if "amodal_segmentation" in a}

    @property
    def occlusion_rate(self):
        """float64 occluded share of each of object_labels' amodal masks (from coco.json)."""
        anns = self.sequence._annotations(self.index)
        return np.array([anns.get(int(l), {}).get("occlusion_rate", np.nan) for l in self.object_labels])


class Sequence:
    """One built sequence: OUT/<id>/ with stats.json and labels/."""

    def __init__(self, corpus, seq_id):
        self.corpus = corpus
        self.id = seq_id
        self.dir = os.path.join(corpus.out, *seq_id.split("/"))
        with open(os.path.join(self.dir, "stats.json"), encoding="utf-8") as f:
            stats = json.load(f)
        self.width, self.height = int(stats["width"]), int(stats["height"])
        c = stats["camera"]
        self.camera = Camera(c["fx"], c["fy"], c["cx"], c["cy"], c["depth_scale"])
        self._frame_stats = stats["frame_stats"]
        self.stems = [f["stem"] for f in self._frame_stats]
        obj = stats["objects"]
        self._classes = {int(o["label"]): (o["class"] if o["class"] is not None else "object") for o in obj}
        # Per object (placed in frame k = label), as numpy arrays.
        self.objects = {
            "label": np.array([o["label"] for o in obj], dtype=np.uint16),
            "placed_in": np.array([o["label"] for o in obj], dtype=np.int64),  # the frame index k
            "pixels_placed": np.array([o["pixels_placed"] for o in obj], dtype=np.int64),
            "pixels_last_frame": np.array([o["pixels_last_frame"] for o in obj], dtype=np.int64),
            "class": [self._classes[int(o["label"])] for o in obj],
        }
        self._coco = None

    def __repr__(self):
        return f"Sequence({self.id!r}, {len(self)} frames)"

    def __len__(self):
        return len(self._frame_stats)

    def __getitem__(self, position):
        if isinstance(position, str):
            position = self.stems.index(position)
        if position < 0:
            position += len(self)
        if not 0 <= position < len(self):
            raise IndexError(position)
        return Frame(self, position)

    def __iter__(self):
        return (Frame(self, i) for i in range(len(self)))

    def class_of(self, label):
        return self._classes.get(int(label), "object")

    def _data_dir(self):
        root = self.corpus.dataset
        if root is None:
            return None
        if os.path.isdir(os.path.join(root, "depth")):  # the dataset is this one sequence
            return root
        return os.path.join(root, *self.id.split("/"))

    def _annotations(self, index):
        """{object label: annotation} of frame k = index, from the sequence's coco.json."""
        if self._coco is None:
            path = os.path.join(self.dir, "coco.json")
            by_frame = {}
            if os.path.exists(path):
                with open(path, encoding="utf-8") as f:
                    doc = json.load(f)
                frame_of = {im["id"]: int(im["frame_index"]) for im in doc["images"]}
                for a in doc["annotations"]:
                    by_frame.setdefault(frame_of[a["image_id"]], {})[int(a["object_label"])] = a
            self._coco = by_frame
        return self._coco.get(index, {})


class Corpus:
    """The sequences of a build output directory, sorted by id.

    `dataset`: the dataset directory the build read (for rgb/depth when the output has no OCID
    layout); default: the path recorded in OUT/dataset_stats.json, when it exists from here.
    """

    def __init__(self, out, dataset=None):
        self.out = os.fspath(out)
        if not os.path.isdir(self.out):
            raise FileNotFoundError(f"{self.out}: not a directory")
        if dataset is None:
            stats = os.path.join(self.out, "dataset_stats.json")
            if os.path.exists(stats):
                with open(stats, encoding="utf-8") as f:
                    recorded = json.load(f).get("run", {}).get("dataset")
                if recorded and os.path.isdir(recorded):
                    dataset = recorded
        self.dataset = os.fspath(dataset) if dataset is not None else None
        ids = []
        for root, dirs, files in os.walk(self.out):
            dirs[:] = sorted(d for d in dirs if not d.startswith("."))
            if "stats.json" in files and os.path.isdir(os.path.join(root, "labels")):
                rel = os.path.relpath(root, self.out)
                ids.append("/".join(rel.split(os.sep)) if rel != "." else os.path.basename(os.path.abspath(self.out)))
                dirs[:] = []
        self.sequences = [Sequence(self, i) for i in sorted(ids, key=lambda s: s.encode("utf-8"))]
        self._by_id = {s.id: s for s in self.sequences}

    def __repr__(self):
        return f"Corpus({self.out!r}, {len(self.sequences)} sequences)"

    def __len__(self):
        return len(self.sequences)

    def __getitem__(self, key):
        return self._by_id[key] if isinstance(key, str) else self.sequences[key]

    def __iter__(self):
        return iter(self.sequences)

    def frames(self):
        """Every frame of every sequence, in sequence and frame order."""
        for s in self.sequences:
            yield from s


class FrameDataset:
    """Every frame of a corpus as a map-style dataset: len(), [i] -> dict of numpy arrays.

    Works with torch.utils.data.DataLoader (its default collate stacks the arrays; the labels
    are int32 because torch's collate has no uint16). `fields`: any of "rgb", "depth",
    "labels", "points", "intrinsics", "objects" (per-object arrays of varying length: with
    batch_size > 1 give DataLoader a collate_fn). `with_empty`: include frame 1 of each
    sequence (the empty scene). Picklable (workers get a copy; nothing is held open).
    """

    FIELDS = ("rgb", "depth", "labels", "points", "intrinsics", "objects")

    def __init__(self, out, fields=("rgb", "depth", "labels", "points", "intrinsics"), dataset=None, with_empty=True):
        unknown = set(fields) - set(self.FIELDS)
        if unknown:
            raise ValueError(f"unknown fields {sorted(unknown)}; choose from {self.FIELDS}")
        self.corpus = Corpus(out, dataset)
        self.fields = tuple(fields)
        self.items = [(si, p) for si, s in enumerate(self.corpus.sequences) for p in range(len(s))
                      if with_empty or s._frame_stats[p]["index"] >= 2]

    def __len__(self):
        return len(self.items)

    def __getitem__(self, i):
        si, p = self.items[i]
        frame = self.corpus.sequences[si][p]
        item = {"sequence": frame.sequence.id, "stem": frame.stem, "frame_index": frame.index}
        if "rgb" in self.fields:
            rgb = frame.rgb
            if rgb is None:
                raise LookupError(f"{frame.sequence.id}/{frame.stem}: no rgb image")
            item["rgb"] = rgb
        if "depth" in self.fields:
            item["depth"] = frame.depth
        if "labels" in self.fields:
            item["labels"] = frame.labels.astype(np.int32)
        if "points" in self.fields:
            item["points"] = frame.points
        if "intrinsics" in self.fields:
            item["intrinsics"] = frame.intrinsics.astype(np.float32)
        if "objects" in self.fields:
            item["object_labels"] = frame.object_labels.astype(np.int32)
            item["object_pixels"] = frame.object_pixels
            item["object_classes"] = frame.object_classes
        return item
