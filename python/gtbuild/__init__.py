"""Read a corpus built by gtbuild (``gtbuild build DATASET --out OUT``) with numpy and OpenCV.

    import gtbuild
    corpus = gtbuild.Corpus("OUT")                 # every sequence of the build
    seq = corpus["indoor-table/seq000"]            # or corpus.sequences[0]
    frame = seq[2]                                 # frame k = 3 (0-based position 2)
    frame.rgb, frame.depth, frame.labels, frame.points, seq.camera.K

    dataset = gtbuild.FrameDataset("OUT")          # len() / [i]: dicts of numpy arrays,
                                                   # usable by torch.utils.data.DataLoader

Only numpy and OpenCV (Debian: python3-numpy, python3-opencv); torch is never imported.
Label images use gtbuild's encoding (0 none, 1 background, k >= 2 the object placed
before frame k). What is read from where: docs/training.md.
"""

from .loader import Camera, Corpus, Frame, FrameDataset, Sequence, decode_rle, read_pcd

__all__ = ["Camera", "Corpus", "Frame", "FrameDataset", "Sequence", "decode_rle", "read_pcd"]
