import io

from shaketable.progress import Progress


class Terminal(io.StringIO):
    def isatty(self):
        return True


def test_draws_on_a_terminal_only():
    tty = Terminal()
    bar = Progress(4, stream=tty)
    for _ in range(4):
        bar.step("x")
    assert "4/4" in tty.getvalue() and tty.getvalue().endswith("\n")
    plain = io.StringIO()
    Progress(4, stream=plain).step()
    assert plain.getvalue() == ""
    quiet = Terminal()
    Progress(4, stream=quiet, quiet=True).step()
    assert quiet.getvalue() == ""


def test_callback_form():
    tty = Terminal()
    bar = Progress(1, stream=tty)
    bar.callback(3, 10, 0.5)
    assert "3/10" in tty.getvalue() and "best 0.5" in tty.getvalue()
