"""Fuzz the Universal File Format reader (pyuff; dataset 58 time series)."""

from _harness import Harness, main


def _dataset58(x, fs, binary, name):
    import numpy as np
    import pyuff

    axes = {f"{axis}_{field}": value for axis in ("orddenom", "z_axis")
            for field, value in (("spec_data_type", 0), ("len_unit_exp", 0), ("force_unit_exp", 0),
                                 ("temp_unit_exp", 0), ("axis_units_lab", "NONE"))}
    return pyuff.prepare_58(
        binary=binary, id1=name, id2="NONE", id3="NONE", id4="NONE", id5="NONE", func_type=1, ver_num=0,
        load_case_id=0, rsp_ent_name="NONE", rsp_node=1, rsp_dir=3, ref_ent_name="NONE", ref_node=0, ref_dir=0,
        ord_data_type=4, num_pts=x.size, abscissa_spacing=1, abscissa_min=0.0, abscissa_inc=1 / fs,
        z_axis_value=0.0, abscissa_spec_data_type=17, abscissa_len_unit_exp=0, abscissa_force_unit_exp=0,
        abscissa_temp_unit_exp=0, abscissa_axis_units_lab="s", ordinate_spec_data_type=12, ordinate_len_unit_exp=1,
        ordinate_force_unit_exp=0, ordinate_temp_unit_exp=0, ordinate_axis_units_lab="m/s^2", data=x,
        x=np.arange(x.size) / fs, **axes)


def seeds(folder):
    import numpy as np
    import pyuff

    x = np.sin(np.arange(16) / 3.0)
    pyuff.UFF(str(folder / "ascii.uff")).write_sets(_dataset58(x, 1000.0, 0, "table accel"), mode="overwrite")
    pyuff.UFF(str(folder / "binary.uff")).write_sets(_dataset58(x, 1000.0, 1, "table accel"), mode="overwrite")
    pyuff.UFF(str(folder / "two.uff")).write_sets([_dataset58(x[:8], 500.0, 0, "a"),
                                                   _dataset58(2 * x[:8], 500.0, 0, "b")],
                                                  mode="overwrite")
    header = pyuff.prepare_151(model_name="shake", description="table", db_app="x", date_db_created="01-Jan-26",
                               time_db_created="00:00:00", version_db1=1, version_db2=0, file_type=0,
                               date_db_saved="01-Jan-26", time_db_saved="00:00:00", program="p",
                               date_db_written="01-Jan-26", time_db_written="00:00:00")
    nodes = pyuff.prepare_15(node_nums=[1, 2], def_cs=[0, 0], disp_cs=[0, 0], color=[1, 1],
                             x=[0.0, 1.0], y=[0.0, 0.0], z=[0.0, 0.0])
    pyuff.UFF(str(folder / "mixed.uff")).write_sets([header, nodes, _dataset58(x[:8], 100.0, 0, "c")], mode="overwrite")


HARNESS = Harness(name="uff", suffix=".uff", seeds=seeds, instrument=("pyuff",))

if __name__ == "__main__":
    main(HARNESS)
