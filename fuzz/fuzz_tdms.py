"""Fuzz the NI TDMS reader (npTDMS)."""

from _harness import Harness, main


def seeds(folder):
    import numpy as np
    from nptdms import ChannelObject, GroupObject, RootObject, TdmsWriter

    x = np.sin(np.arange(24) / 3.0)
    with TdmsWriter(folder / "one.tdms") as w:
        w.write_segment([ChannelObject("table", "accel", x,
                                       properties={"wf_increment": 0.001, "unit_string": "m/s^2"})])
    with TdmsWriter(folder / "two_segments.tdms") as w:
        w.write_segment([RootObject(properties={"name": "run"}), GroupObject("g", properties={"k": 1}),
                         ChannelObject("g", "a", x[:8].astype(np.int32), properties={"wf_increment": 0.01}),
                         ChannelObject("g", "b", x[:8].astype(np.float32))])
        w.write_segment([ChannelObject("g", "a", x[8:16].astype(np.int32))])
    with TdmsWriter(folder / "strings.tdms") as w:
        w.write_segment([ChannelObject("g", "s", np.array(["a", "bc"])),
                         ChannelObject("g", "t", x[:4], properties={"wf_increment": "0.5"})])


HARNESS = Harness(name="tdms", suffix=".tdms", seeds=seeds, instrument=("nptdms",))

if __name__ == "__main__":
    main(HARNESS)
