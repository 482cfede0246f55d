"""Every project exception crosses a process boundary intact: pickled and unpickled with its fields."""
import pickle

import pytest

import robot_models.errors as model_errors
import trainer.errors as trainer_errors
import trainer.playback  # noqa: F401  (defines UnplayableSamplesError, RetimeInfeasible)
import trainer.studies.analysis.servo  # noqa: F401  (AnalysisError)


def _all_subclasses(*roots):
    seen, todo = [], list(roots)
    while todo:
        c = todo.pop()
        if c not in seen:
            seen.append(c)
            todo.extend(c.__subclasses__())
    return seen


CLASSES = _all_subclasses(trainer_errors.TrainerError, model_errors.ModelError)


def _example(cls):
    """An instance with every field set to a distinctive value."""
    from trainer.playback.joint_path import UnplayableSamplesError
    from trainer.playback.retime import RetimeInfeasible

    if issubclass(cls, UnplayableSamplesError):
        return cls("2 of 9 samples cannot be played back", [3, 4], [("out of reach", [3, 4])])
    if issubclass(cls, RetimeInfeasible):
        return cls("no timing", s=1.25)
    if issubclass(cls, model_errors.SingularityError):
        return cls("elbow", "c23 -> 0")
    return cls(f"a {cls.__name__} message")


def test_every_error_module_class_is_covered():
    names = {c.__name__ for c in CLASSES}
    for mod in (trainer_errors, model_errors):
        for name, obj in vars(mod).items():
            if isinstance(obj, type) and issubclass(obj, BaseException):
                assert name in names


@pytest.mark.parametrize("cls", CLASSES, ids=lambda c: c.__name__)
def test_error_round_trips_through_pickle_with_its_fields(cls):
    exc = _example(cls)
    exc.extra_note = {"path": [1.0, 2.0]}  # a field added after construction travels too
    back = pickle.loads(pickle.dumps(exc))
    assert type(back) is cls
    assert str(back) == str(exc) and back.args == exc.args
    assert vars(back) == vars(exc)
    assert getattr(back, "exit_code", None) == getattr(exc, "exit_code", None)


def test_unplayable_samples_survive_a_worker_process():
    """The GUI's planner pool: the error comes back whole and the pool still works."""
    import concurrent.futures
    import multiprocessing

    from trainer.playback.joint_path import UnplayableSamplesError

    with concurrent.futures.ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("spawn")) as pool:
        with pytest.raises(UnplayableSamplesError) as info:
            pool.submit(_raise_unplayable).result(timeout=120)
        assert info.value.samples == [5, 6] and info.value.problems == [("beyond a joint limit", [5, 6])]
        assert pool.submit(int, "7").result(timeout=60) == 7


def _raise_unplayable():
    from trainer.playback.joint_path import UnplayableSamplesError

    raise UnplayableSamplesError("2 samples", [5, 6], [("beyond a joint limit", [5, 6])])
