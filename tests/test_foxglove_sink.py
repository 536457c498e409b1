"""The file foxglove-sdk writes into: a readable MCAP on disk at every commit
(phast.interop.foxglove.sink)."""

from __future__ import annotations

from mcap.reader import make_reader
from mcap.stream_reader import StreamReader

from phast.interop.foxglove import FoxgloveOutput
from phast.interop.foxglove.sink import RecordingFile


def _messages(path) -> int:
    with open(path, "rb") as f:
        n = sum(1 for _ in make_reader(f).iter_messages())
    with open(path, "rb") as f:
        list(StreamReader(f, validate_crcs=True).records)  # reads to the end without error
    return n


def test_the_file_reads_back_while_it_is_written_and_after(tmp_path):
    path = tmp_path / "r.mcap"
    out = FoxgloveOutput(record=path)
    out.json_channel("/x", {"title": "x", "type": "object"})
    for i in range(5000):
        out.log_json("/x", {"i": i, "pad": "p" * 50}, 1_000_000_000 + i)
        if i == 2999:
            out.flush()
    # A killed writer leaves this on disk: the commits so far, then a provisional footer.
    assert _messages(path) >= 3000
    with open(path, "rb") as f:
        assert make_reader(f).get_summary() is None
    out.close()
    assert _messages(path) == 5000
    with open(path, "rb") as f:
        assert make_reader(f).get_summary() is not None
    assert not path.read_bytes().endswith(b"\x89MCAP0\r\n" * 2)


def test_a_failed_write_is_kept_not_raised(tmp_path):
    f = RecordingFile("/dev/full")
    assert f.write(b"\x89MCAP0\r\n") == 8
    f.flush()
    assert f.error is not None and f.error.strerror
    assert f.write(b"more") == 4  # dropped, quietly
    f.close()
