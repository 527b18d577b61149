"""The exact backend (`--solver Z3`, compiler/backends/z3): the MILP's exact form, solved by z3's optimiser.

* the shared corpus compiles with Z3 to the same status and exactly the same optimum as its known best
  makespan (every corpus model is small enough: the largest, singing, takes a few seconds);
* a strict inequality is kept strict: an infimum that a margin of 1e-4 would hide is reported as not
  attained; a window that float bounds would close is found;
* the exact form has what the float model has (columns, strict rows as `<`, no derived bound), and the
  float model does no exact work;
* time limit, gap and the solver table.
"""
from __future__ import annotations

from fractions import Fraction
from pathlib import Path

import pytest
from tgolc.compiler.api import compile_file, compile_model, load_model_text

from tests.cases import COMPILED_CASES, OPEN_BUGS

pytest.importorskip("z3")

ROOT_COFFEE = Path(__file__).resolve().parent.parent / "examples" / "coffee.gol"


def _case_params():
    return [pytest.param(c, id=c.id, marks=[pytest.mark.xfail(strict=True, reason=OPEN_BUGS[c.id])]
                         if c.id in OPEN_BUGS else []) for c in COMPILED_CASES]


@pytest.mark.parametrize("case", _case_params())
def test_the_corpus_compiles_with_z3_to_its_best_makespan(case):
    result = compile_file(case.program, horizon=case.horizon, solver="Z3", time_limit=120)
    if case.status == "no-execution":
        assert result.status == "infeasible", result.message
        assert result.schedule is None
        return
    if not case.attained:  # an infimum no execution reaches
        assert result.status == "feasible", result.message
        assert f"the infimum {case.best_makespan} is not attained" in result.message
        assert result.objective > case.best_makespan and result.check.valid
        return
    assert result.status == "optimal", result.message
    assert result.objective == case.best_makespan
    assert result.check is not None and result.check.valid


CLOSE_STRICT = """action a(t) poss t > 5;
action b(t) poss t >= 5.00005;
main { pi t [ a(t) ] | pi t [ b(t) ] }
"""


def test_a_strict_bound_closer_than_the_float_margin_is_an_open_infimum_with_z3():
    """a(t) can come as near 5 as it likes: the infimum 5 is below b's 5.00005, and not attained. A margin of
    1e-4 for `t > 5` would make a need t >= 5.0001 and call b(5.00005) optimal."""
    result = compile_model(load_model_text(CLOSE_STRICT, "close.gol"), solver="Z3")
    assert result.status == "feasible", result.message
    assert "the infimum 5 is not attained" in result.message
    assert [a.name for a in result.schedule.actions] == ["a"]
    assert result.check.valid


@pytest.mark.parametrize("solver", ["HIGHS", "Z3"])
@pytest.mark.parametrize("encoding", ["steps", "arcs"])
def test_a_strict_bound_closer_than_the_margin_is_never_called_optimal(solver, encoding):
    result = compile_model(load_model_text(CLOSE_STRICT, "close.gol"), solver=solver, encoding=encoding)
    assert result.status != "optimal", result.message
    assert result.check.valid


@pytest.mark.parametrize("encoding", ["steps", "arcs"])
def test_a_point_window_that_float_bounds_would_close_is_found(encoding):
    """The window [5.00005, 5.00005] as a float is not 5.00005: an exact model that took the LP-derived float
    bounds of the time column as exact bounds would be infeasible (a wrong `infeasible`). The exact form
    keeps only the program's rows, exactly, and the box."""
    text = "action a(t) poss t >= 5.00005 and t <= 5.00005;\nmain { pi t [ a(t) ] }\n"
    result = compile_model(load_model_text(text, "point.gol"), solver="Z3", encoding=encoding)
    assert (result.status, result.objective) == ("optimal", Fraction("5.00005")), result.message


def test_a_strict_row_on_a_fluent_sum_is_exact():
    """`cost < 1` where cost is 1/3 + 1/3 + 1/3 = 1 exactly after three actions: a fourth is not possible,
    so the best cost is 2/3 (relaxed to `cost <= 1`, four actions would give 4/3)."""
    text = ("fluent cost: number { initially 0; = cost + 1/3 after a(t); }\naction a(t) poss cost < 1;\n"
            "action done(t);\nmaximize cost;\nmain { a(now); a(now); a(now); a(now); done(now) | a(now); a(now); done(now) }\n")
    result = compile_model(load_model_text(text, "thirds.gol"), solver="Z3", horizon=5)
    assert (result.status, result.objective) == ("optimal", Fraction(2, 3)), result.message
    assert [a.name for a in result.schedule.actions] == ["a", "a", "done"]


def _models(text: str, horizon: int):
    from tgolc.compiler.backends.milp.encode import encode
    from tgolc.compiler.passes.chains import compress
    from tgolc.compiler.passes.ground import ground

    aut = compress(ground(load_model_text(text, "m.gol")))
    return encode(aut, horizon, ("makespan", None))


def test_the_exact_form_has_the_float_models_columns_and_strict_rows():
    m = _models(CLOSE_STRICT, 1)
    assert m.exact is None  # the float path records nothing exact
    exact = m.exact_form()
    assert len(exact.lower) == len(m.names) and exact.integer == list(m.integer)
    strict = [r for r in exact.rows if r.op == "<"]
    assert strict and all(r.on for r in strict)  # `t > 5` under its edge's selector, as `5 - t < 0`
    assert any(r.rhs == Fraction(-5) for r in strict)
    weak = [r for r in exact.rows if r.op == "<=" and Fraction("-5.00005") == r.rhs]
    assert weak  # `t >= 5.00005` with its exact constant
    tau0 = m.tau_cols[0]
    assert exact.lower[tau0] == exact.upper[tau0] == 0  # the start, exactly; other bounds are the box
    assert all(isinstance(v, Fraction) for r in exact.rows for v in (*r.coeffs.values(), r.rhs))


def test_the_float_model_is_unchanged_by_the_exact_mode():
    """The same matrices whether or not the encoder also records the exact rows."""
    from tgolc.compiler.api import load_model
    from tgolc.compiler.backends.milp.encode import Encoder
    from tgolc.compiler.passes.chains import compress
    from tgolc.compiler.passes.ground import ground

    aut = compress(ground(load_model(ROOT_COFFEE)))
    plain = Encoder(aut, 9, ("makespan", None)).build()
    exact = Encoder(aut, 9, ("makespan", None), exact=True).build()
    assert plain.names == exact.names
    for a, b in ((plain.A_ub, exact.A_ub), (plain.A_eq, exact.A_eq)):
        assert a.shape == b.shape and (a.scipy() != b.scipy()).nnz == 0
    assert (plain.b_ub == exact.b_ub).all() and (plain.b_eq == exact.b_eq).all() and (plain.c == exact.c).all()


def test_a_time_limit_too_short_for_z3_is_feasible_or_unknown_never_optimal():
    """coffee with 16 people is past what z3 solves quickly (docs/encoding.md, "The exact backend"): at a
    short limit the answer is an honest `feasible` (a checked schedule) or `unknown`."""
    from tgolc.benchmarks.generators.coffee import generate

    result = compile_model(load_model_text(generate(16, 1), "coffee16.gol"), solver="Z3", time_limit=3)
    assert result.status in ("feasible", "unknown"), result.message
    if result.schedule is not None:
        assert result.check is None or result.check.valid


def test_a_gap_is_honoured_by_proving_the_optimum():
    result = compile_file(ROOT_COFFEE, solver="Z3", gap=0.5)
    assert (result.status, result.objective, result.gap) == ("optimal", 155, 0.0)


def test_z3_is_in_the_solver_table_and_available_without_importing_it():
    import sys

    from tgolc.compiler.backends.milp.backend import SOLVERS, available

    had = "z3" in sys.modules
    assert "Z3" in SOLVERS and available("Z3")
    assert had or "z3" not in sys.modules


def test_an_infeasible_program_is_proven_infeasible_by_z3():
    text = "action a(t) poss t > 5 and t < 5.00001 and t * 100000 = 500000;\nmain { pi t [ a(t) ] }\n"
    result = compile_model(load_model_text(text, "none.gol"), solver="Z3", horizon=1)
    assert result.status == "infeasible", result.message


