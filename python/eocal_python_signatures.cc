// The `eocal` Python module: real signatures (inspect.signature, help()) for the functions whose
// keywords are the option table's (refine, calibrate), made from the table itself so that they
// cannot drift from it.
#include <pybind11/eval.h>
#include <pybind11/pybind11.h>

namespace py = pybind11;

void AddSignatures(py::module_& m) {
  py::exec(R"py(
import functools as _functools
import inspect as _inspect

def _option_default(o):
    text, kind = o["default"], o["kind"]
    if o["name"] == "threads":
        return 1  # the library's default (the CLI's is 0, every core)
    if kind == "number":
        return float(text)
    if kind == "integer":
        return int(text)
    if kind == "bool":
        return text == "true"
    if kind == "list":
        return [item for item in text.split(",") if item]
    return text

def _with_table_signature(f, with_method):
    P = _inspect.Parameter
    params = [P("obs", P.POSITIONAL_OR_KEYWORD)]
    for o in options():
        if o["name"] == "method" and not with_method:
            continue
        params.append(P(o["name"], P.KEYWORD_ONLY, default=_option_default(o)))
    @_functools.wraps(f)
    def wrapper(*args, **kwargs):
        return f(*args, **kwargs)
    wrapper.__signature__ = _inspect.Signature(params)
    return wrapper

refine = _with_table_signature(refine, False)
calibrate = _with_table_signature(calibrate, True)
del _with_table_signature
)py",
           m.attr("__dict__"));
}
