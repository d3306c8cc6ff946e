"""The small compiled linear algebra of the model-based laws, against numpy's LAPACK."""
from __future__ import annotations

import numpy as np
import pytest

from avsc.control.controllers.linalg import damped_inverse_into, spd_inverse_into, sym_eig_into


@pytest.mark.parametrize("n", [2, 3, 5, 8])
def test_jacobi_eigen_matches_lapack(n):
    rng = np.random.default_rng(n)
    for _ in range(5):
        B = rng.normal(size=(n, n))
        A = B + B.T
        w = np.empty(n)
        V = np.empty((n, n))
        sym_eig_into(A, w, V)
        np.testing.assert_allclose(np.sort(w), np.linalg.eigvalsh(A), rtol=0, atol=1e-12 * np.abs(A).max())
        np.testing.assert_allclose(V.T @ V, np.eye(n), atol=1e-13)
        np.testing.assert_allclose(V @ np.diag(w) @ V.T, A, atol=1e-12 * np.abs(A).max())


def test_damped_inverse_is_exact_away_from_singularities():
    rng = np.random.default_rng(3)
    B = rng.normal(size=(3, 3)) + 3.0 * np.eye(3)
    A = B @ B.T
    assert np.sqrt(np.linalg.eigvalsh(A).min()) > 0.5
    Ainv = np.empty((3, 3))
    lam2 = damped_inverse_into(A, 0.05, 0.1, Ainv)
    assert lam2 == 0.0
    np.testing.assert_allclose(Ainv, np.linalg.inv(A), rtol=1e-12, atol=1e-14)


def test_damped_inverse_near_a_singularity_follows_the_damping_law():
    """lambda^2 = lambda_max^2 (1 - (sigma_min/eps)^2) below eps (Chiaverini et al. 1994)."""
    U, _ = np.linalg.qr(np.random.default_rng(4).normal(size=(3, 3)))
    sig = np.array([1.3, 0.7, 0.02])  # sigma_min = 0.02 < eps = 0.05
    A = U @ np.diag(sig**2) @ U.T
    Ainv = np.empty((3, 3))
    lam2 = damped_inverse_into(A, 0.05, 0.1, Ainv)
    expected = 0.1**2 * (1.0 - (0.02 / 0.05) ** 2)
    assert lam2 == pytest.approx(expected, rel=1e-10)
    np.testing.assert_allclose(Ainv, np.linalg.inv(A + expected * np.eye(3)), rtol=1e-10)
    # an exactly singular matrix: finite, damped by lambda_max^2
    Asing = U @ np.diag([1.0, 0.5, 0.0]) @ U.T
    lam2 = damped_inverse_into(Asing, 0.05, 0.1, Ainv)
    assert lam2 == pytest.approx(0.01, rel=1e-9)
    np.testing.assert_allclose(Ainv, np.linalg.inv(Asing + 0.01 * np.eye(3)), rtol=1e-9)


@pytest.mark.parametrize("n", [2, 3, 6])
def test_cholesky_inverse(n):
    rng = np.random.default_rng(10 + n)
    B = rng.normal(size=(n, n))
    M = B @ B.T + n * np.eye(n)
    Minv = np.empty((n, n))
    spd_inverse_into(M, Minv)
    np.testing.assert_allclose(Minv, np.linalg.inv(M), rtol=1e-12, atol=1e-14)


@pytest.mark.parametrize("n", [1, 3, 6])
def test_cholesky_factor_and_solve_match_lapack(n):
    from avsc.control.controllers.linalg import cholesky_into, cholesky_solve

    rng = np.random.default_rng(20 + n)
    B = rng.normal(size=(n, n))
    A = B @ B.T + n * np.eye(n)
    L = np.full((n + 1, n + 1), 9.0)                  # a larger buffer: only L[:n, :n] is written
    assert cholesky_into(A, n, L)
    np.testing.assert_allclose(L[:n, :n], np.linalg.cholesky(A), rtol=1e-12, atol=1e-14)
    assert np.all(L[n, :] == 9.0) and np.all(L[:, n] == 9.0)
    y = rng.normal(size=n)
    x = np.append(y, 5.0)
    cholesky_solve(L, n, x)
    np.testing.assert_allclose(x[:n], np.linalg.solve(A, y), rtol=1e-12, atol=1e-14)
    assert x[n] == 5.0
    inplace = A.copy()                                # factored in place, as the QP solver does
    assert cholesky_into(inplace, n, inplace)
    np.testing.assert_allclose(inplace, np.linalg.cholesky(A), rtol=1e-12, atol=1e-14)


NOT_POSITIVE_DEFINITE = [np.array([[1.0, 0.0], [0.0, -1.0]]), np.array([[1.0, 1.0], [1.0, 1.0]]),
                         np.array([[np.nan, 0.0], [0.0, 1.0]])]


@pytest.mark.parametrize("A", NOT_POSITIVE_DEFINITE)
def test_the_cholesky_factor_of_a_matrix_that_is_not_positive_definite_is_refused(A):
    from avsc.control.controllers.linalg import cholesky_into

    assert not cholesky_into(A, 2, np.empty((2, 2)))


@pytest.mark.parametrize("A", NOT_POSITIVE_DEFINITE)
def test_the_spd_inverse_of_a_matrix_that_is_not_positive_definite_is_nan_throughout(A):
    """Never a guess, nor an exception from compiled code (a singular M raised ZeroDivisionError before)."""
    Minv = np.zeros((2, 2))
    spd_inverse_into(A, Minv)
    assert np.isnan(Minv).all()
