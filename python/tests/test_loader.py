"""The Python loader (python/gtbuild) on a corpus built by the gtbuild binary, checked against
the files as the public OCID / UOIS-Net loaders read them (ocid_reference.py), against the
synthetic reference, and for use by a PyTorch DataLoader."""

import json
import os
import pickle

import cv2
import numpy as np
import pytest

import gtbuild
import ocid_reference


def rank(labels):
    """Labels as the OCID loader processes them: 0 and 1 -> 0, objects -> 1..K in increasing order."""
    l = labels.astype(np.int64).copy()
    l[l == 1] = 0
    return ocid_reference.process_label(l)


@pytest.fixture(scope="module")
def ocid(corpus_dir):
    return gtbuild.Corpus(os.path.join(corpus_dir, "ocid"), dataset=os.path.join(corpus_dir, "data"))


def test_corpus_lists_every_sequence(ocid, corpus_dir):
    ids = json.load(open(os.path.join(corpus_dir, "ref", "corpus.json")))["sequence_ids"]
    assert [s.id for s in ocid] == sorted(ids)
    for s in ocid:
        assert len(s) == len(s.stems) >= 2
        assert s.width == 640 and s.height == 480


def test_ocid_loader_logic_gives_the_loaders_arrays(ocid, corpus_dir):
    """Done-when of issue 20: OCIDObject's logic on the OCID-layout output = the Python loader."""
    out = os.path.join(corpus_dir, "ocid")
    paths = ocid_reference.list_dataset(out)
    expected = sum(len(s) for s in ocid)
    assert len(paths) == expected  # every frame is found by the '**/*seq*' + rgb/*.png listing
    table_objects = 0
    for path in paths:
        seq_dir = os.path.dirname(os.path.dirname(str(path)))
        seq_id = "/".join(os.path.relpath(seq_dir, out).split(os.sep))
        frame = ocid[seq_id][os.path.splitext(os.path.basename(str(path)))[0]]
        bgr, labels, xyz = ocid_reference.get_item(path)
        np.testing.assert_array_equal(bgr[..., ::-1], frame.rgb)
        mine = frame.labels
        np.testing.assert_array_equal(labels, rank(mine))
        # No object is lost to the loader's table rule (2 -> 0 when 'table' is in the path).
        assert labels.max() == len(frame.object_labels)
        if "table" in seq_id:
            table_objects += len(frame.object_labels)
        np.testing.assert_array_equal(xyz, np.nan_to_num(frame.points, nan=0.0))
    assert table_objects > 0  # the corpus has a table scene, where the rule matters


def test_points_are_the_depth_back_projected(ocid):
    for s in ocid:
        K = s.camera.K
        for frame in s:
            p, d = frame.points, frame.depth
            defined = d > 0
            np.testing.assert_array_equal(np.isfinite(p[..., 2]), defined)
            # The PCD holds the float depth, depth/ the same rounded to mm.
            assert np.abs(p[..., 2][defined] - d[defined]).max() <= 0.0005 + 1e-6
            v, u = np.nonzero(defined)
            z = p[v, u, 2].astype(np.float64)
            np.testing.assert_allclose(p[v, u, 0], (u - K[0, 2]) * z / K[0, 0], rtol=0, atol=1e-5)
            np.testing.assert_allclose(p[v, u, 1], (v - K[1, 2]) * z / K[1, 1], rtol=0, atol=1e-5)


def test_uois_depth_reading_equals_the_loaders_depth(ocid):
    for s in ocid:
        for frame in s:
            np.testing.assert_array_equal(
                ocid_reference.uois_depth(os.path.join(s.dir, "depth", frame.stem + ".png")), frame.depth)


def test_labels_and_objects_match_the_build(ocid):
    for s in ocid:
        for frame in s:
            labels = frame.labels
            assert labels.dtype == np.uint16
            present = np.unique(labels)
            np.testing.assert_array_equal(frame.object_labels, present[present >= 2])
            for label, n in zip(frame.object_labels, frame.object_pixels):
                assert n == np.count_nonzero(labels == label)
            assert frame.object_classes == [s.class_of(l) for l in frame.object_labels]
            # label/ holds the same labels in OCID's values.
            ocid_values = cv2.imread(os.path.join(s.dir, "label", frame.stem + ".png"), cv2.IMREAD_UNCHANGED)
            shift = 1 if "table" in s.id else 0
            expect = labels.copy()
            expect[labels >= 2] += shift
            np.testing.assert_array_equal(ocid_values, expect)
        assert list(s.objects["label"]) == list(range(2, len(s) + 1))


def test_classes_of_set_class_edits(ocid):
    """run_pytest.sh names object 2 of indoor-table/seq000 "mug" (a set_class edit); the rest are "object"."""
    named = ocid["indoor-table/seq000"]
    assert list(named.objects["label"]) == [2, 3, 4]
    assert named.objects["class"] == ["mug", "object", "object"]
    frame = named[2]  # k = 3: objects 2 and 3
    assert list(frame.object_labels) == [2, 3] and frame.object_classes == ["mug", "object"]
    # COCO: categories from the class names, each annotation in its object's category.
    for s in ocid:
        if s is not named:
            assert all(c == "object" for c in s.objects["class"])
        doc = json.load(open(os.path.join(s.dir, "coco.json")))
        names = {c["id"]: c["name"] for c in doc["categories"]}
        assert sorted(names.values()) == (["mug", "object"] if s is named else ["object"])
        for a in doc["annotations"]:
            assert names[a["category_id"]] == ("mug" if s is named and a["object_label"] == 2 else "object")


def test_amodal_masks_from_coco_equal_the_amodal_pngs(ocid):
    checked = 0
    for s in ocid:
        for frame in s:
            labels = frame.labels
            amodal = frame.amodal
            assert sorted(amodal) == [int(l) for l in frame.object_labels]
            for label, mask in amodal.items():
                png = cv2.imread(os.path.join(s.dir, "amodal", frame.stem, f"{label}.png"), cv2.IMREAD_UNCHANGED)
                np.testing.assert_array_equal(mask, png == 255)
                visible = labels == label
                assert np.all(mask[visible])  # the visible mask is part of the amodal mask
                rate = frame.occlusion_rate[list(frame.object_labels).index(label)]
                assert rate == pytest.approx(1 - visible.sum() / mask.sum())
                checked += 1
    assert checked > 0


def test_plain_output_reads_rgb_and_depth_from_the_dataset(corpus_dir, ocid):
    plain = gtbuild.Corpus(os.path.join(corpus_dir, "plain"), dataset=os.path.join(corpus_dir, "data"))
    assert [s.id for s in plain] == [s.id for s in ocid]
    raw_seen = False
    for s, o in zip(plain, ocid):
        for fp, fo in zip(s, o):
            np.testing.assert_array_equal(fp.labels, fo.labels)
            np.testing.assert_array_equal(fp.rgb, fo.rgb)
            if fp.depth_source == "raw":
                raw_seen = True
                with pytest.raises(LookupError, match="--layout ocid"):
                    fp.depth
            else:
                np.testing.assert_array_equal(fp.depth, fo.depth)
                np.testing.assert_array_equal(np.isnan(fp.points), np.isnan(fo.points))
    assert raw_seen


def test_coco_rle_of_every_annotation_decodes_to_the_label_png(ocid):
    for s in ocid:
        doc = json.load(open(os.path.join(s.dir, "coco.json")))
        frames = {im["id"]: im for im in doc["images"]}
        for a in doc["annotations"]:
            im = frames[a["image_id"]]
            labels = cv2.imread(os.path.join(s.dir, im["labels_file"]), cv2.IMREAD_UNCHANGED)
            np.testing.assert_array_equal(gtbuild.decode_rle(a["segmentation"]), labels == a["object_label"])
            assert a["iscrowd"] == 0
        for im in doc["images"]:
            assert im["depth_file_name"] == f"depth/{im['frame']}.png" and im["depth_file_root"] == "output"
            assert im["file_name"] == f"rgb/{im['frame']}.png" and im["file_root"] == "output"
            assert im["depth_scale"] == 0.001
            assert im["intrinsics"]["fx"] == s.camera.fx


def test_decode_rle_known_masks():
    # 3x2 mask, column-major runs: 1 zero, 2 ones, 3 zeros -> pixels (1,0) and (2,0) set... as COCO reads them
    m = gtbuild.decode_rle({"size": [3, 2], "counts": [1, 2, 3]})
    np.testing.assert_array_equal(m, np.array([[False, False], [True, False], [True, False]]))
    # The compressed string of the same counts (rleToString: chr(48 + x) for small x).
    assert np.array_equal(gtbuild.decode_rle({"size": [3, 2], "counts": "123"}), m)
    with pytest.raises(ValueError):
        gtbuild.decode_rle({"size": [3, 2], "counts": [1, 2]})


def test_frame_dataset_is_dataloader_ready(corpus_dir):
    ds = gtbuild.FrameDataset(os.path.join(corpus_dir, "ocid"))
    assert len(ds) == sum(len(s) for s in ds.corpus)
    first = ds[0]
    assert first["rgb"].shape == (480, 640, 3) and first["rgb"].dtype == np.uint8
    assert first["depth"].shape == (480, 640) and first["depth"].dtype == np.float32
    assert first["labels"].dtype == np.int32
    assert first["points"].shape == (480, 640, 3)
    assert first["intrinsics"].shape == (3, 3)
    # What DataLoader needs of a map-style dataset: picklable for its workers, items that stack.
    items = [first, ds[1], ds[2]]
    copy = pickle.loads(pickle.dumps(ds))
    np.testing.assert_array_equal(copy[1]["labels"], items[1]["labels"])
    batch = {k: np.stack([it[k] for it in items]) for k in ("rgb", "depth", "labels", "points", "intrinsics")}
    assert batch["rgb"].shape == (3, 480, 640, 3)
    no_empty = gtbuild.FrameDataset(os.path.join(corpus_dir, "ocid"), fields=("labels", "objects"), with_empty=False)
    assert len(no_empty) == len(ds) - len(ds.corpus)
    assert all(no_empty[i]["frame_index"] >= 2 for i in range(len(no_empty)))
    item = no_empty[0]
    np.testing.assert_array_equal(item["object_labels"], np.unique(item["labels"][item["labels"] >= 2]))
    with pytest.raises(ValueError):
        gtbuild.FrameDataset(os.path.join(corpus_dir, "ocid"), fields=("colour",))


def test_torch_dataloader_if_installed(corpus_dir):
    torch = pytest.importorskip("torch")  # not a dependency: checked when present
    ds = gtbuild.FrameDataset(os.path.join(corpus_dir, "ocid"), fields=("rgb", "depth", "labels"))
    batch = next(iter(torch.utils.data.DataLoader(ds, batch_size=2, num_workers=0)))
    assert tuple(batch["labels"].shape) == (2, 480, 640)


def test_read_pcd_of_the_ocid_cloud_has_the_colours(ocid):
    s = ocid.sequences[0]
    frame = s[1]
    points, colours = gtbuild.read_pcd(os.path.join(s.dir, "pcd", frame.stem + ".pcd"))
    np.testing.assert_array_equal(colours, frame.rgb)
    assert points.shape == (480, 640, 3)
