# The module as a Python user reads it: every public class, function,
# method, property and constructor says what it is, beyond its signature.
import inspect

import dangerfield as df


def described(obj, name):
    """The docstring's text beyond pybind11's signature lines."""
    doc = inspect.getdoc(obj) or ""
    lines = [line for line in doc.splitlines() if line.strip()]
    text = [line for line in lines
            if not line.startswith(name + "(") and not line.startswith("Overloaded function")
            and not line[:1].isdigit()]
    return bool(text)


def public_names():
    for name in sorted(dir(df)):
        if name.startswith("_"):
            continue
        obj = getattr(df, name)
        if inspect.ismodule(obj) or isinstance(obj, (str, int, float, tuple, dict)):
            continue
        yield name, obj
        if inspect.isclass(obj) and not issubclass(obj, BaseException):
            for member in sorted(vars(obj)):
                if member.startswith("_") and member != "__init__":
                    continue
                attr = inspect.getattr_static(obj, member)
                if obj.__module__.startswith("dangerfield") and member == "__init__" and \
                        not hasattr(attr, "__doc__"):
                    continue
                yield f"{name}.{member}", getattr(obj, member)


def test_every_public_name_has_a_docstring():
    missing = [qualified for qualified, obj in public_names()
               if not described(obj, qualified.rsplit(".", 1)[-1])]
    assert missing == [], "no docstring beyond the signature: " + ", ".join(missing)


def test_the_walk_sees_what_it_should():
    names = dict(public_names())
    for expected in ("DangerField.evaluate", "Supervisor.__init__", "Point", "FieldResult.df",
                     "Robot.dof", "Simulation.step"):
        assert expected in names
