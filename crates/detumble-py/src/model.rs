//! `detumble.Model`: a multibody tree from URDF and its dynamics algorithms on numpy vectors.

use crate::arrays::with_vector;
use crate::errors::{from_input, raise};
use detumble::configuration::{check_configuration, check_vector, neutral};
use detumble::dynamics::{
    aba, body_jacobian, center_of_mass, crba, forward_kinematics, kinetic_energy, momentum, rnea, Data, Frame,
};
use detumble::model::urdf::{load_urdf, parse_urdf, RootJoint};
use detumble::Model;
use nalgebra::DMatrix;
use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// A rigid multibody tree (revolute, prismatic, spherical, fixed and free joints) with its
/// dynamics: the floating-base algorithms of ``crates/detumble`` on numpy vectors.
///
/// Conventions (``docs/conventions.md``): configuration ``q`` (``nq``), a free base first as
/// ``[x y z qw qx qy qz]`` [m, -] (unit quaternion, scalar first), then the joints [rad; m];
/// velocity ``v`` (``nv``), a free base as ``[omega_body, v_body]`` [rad/s, m/s] (body frame),
/// then joint rates; generalized forces ``tau`` [N m; N] likewise (base: body-frame
/// ``[torque, force]``). No gravity (orbital free fall). Wrong lengths raise ``ShapeError``,
/// non-finite values or non-unit quaternions ``InputError``.
#[pyclass(name = "Model", module = "detumble")]
pub struct PyModel {
    model: Model,
    data: Data,
    jac: DMatrix<f64>,
}

impl PyModel {
    fn from_model(model: Model) -> Self {
        let data = Data::new(&model);
        let jac = DMatrix::zeros(6, model.nv());
        PyModel { model, data, jac }
    }

    fn check_q(&self, py: Python<'_>, q: &[f64]) -> PyResult<()> {
        check_configuration(&self.model, "q", q).map_err(|e| from_input(py, &e))
    }

    fn check(&self, py: Python<'_>, name: &str, x: &[f64]) -> PyResult<()> {
        check_vector(name, x, self.model.nv()).map_err(|e| from_input(py, &e))
    }

    fn body(&self, py: Python<'_>, body: &Bound<'_, PyAny>) -> PyResult<usize> {
        let nb = self.model.nb();
        if let Ok(i) = body.extract::<usize>() {
            if i < nb {
                return Ok(i);
            }
            return Err(PyValueError::new_err(format!("body index {i} out of range (the model has {nb} bodies)")));
        }
        let name: String = body.extract()?;
        self.model.body_index(&name).ok_or_else(|| {
            raise(
                py,
                "ModelError",
                format!("no body (link) named '{name}' in model '{}'", self.model.name()),
                &[("element", name.as_str().into_pyobject(py).unwrap().into_any().unbind())],
            )
        })
    }
}

fn root_joint(base: &str) -> PyResult<RootJoint> {
    match base {
        "free" => Ok(RootJoint::Free),
        "fixed" => Ok(RootJoint::Fixed),
        _ => Err(PyValueError::new_err(format!("base must be 'free' or 'fixed', got '{base}'"))),
    }
}

/// A world pose as numpy: rotation (3, 3) and position (3,).
type Pose<'py> = (Bound<'py, PyArray2<f64>>, Bound<'py, PyArray1<f64>>);

/// A symmetric `m` as a new numpy matrix: its column-major data is its row-major data.
fn symmetric<'py>(py: Python<'py>, m: &DMatrix<f64>) -> Bound<'py, PyArray2<f64>> {
    let (r, c) = m.shape();
    // SAFETY: every element is written below before the array is handed to Python
    let out = unsafe { PyArray2::<f64>::new(py, [r, c], false) };
    // SAFETY: the array is new, C-contiguous, and not shared yet
    unsafe { out.as_slice_mut() }.expect("a new array is contiguous").copy_from_slice(m.as_slice());
    out
}

/// `m` (column-major) as a new C-ordered numpy matrix.
fn matrix<'py>(py: Python<'py>, m: &DMatrix<f64>) -> Bound<'py, PyArray2<f64>> {
    let (r, c) = m.shape();
    // SAFETY: every element is written below before the array is handed to Python
    let out = unsafe { PyArray2::<f64>::new(py, [r, c], false) };
    {
        // SAFETY: the array is new, C-contiguous, and not shared yet
        let s = unsafe { out.as_slice_mut() }.expect("a new array is contiguous");
        for i in 0..r {
            for j in 0..c {
                s[i * c + j] = m[(i, j)];
            }
        }
    }
    out
}

#[pymethods]
impl PyModel {
    /// A model from a URDF file; ``base``: ``"free"`` (a floating base, Pinocchio's
    /// ``JointModelFreeFlyer``) or ``"fixed"`` (the root link welded to the world).
    /// URDF errors raise ``ModelError`` naming the element.
    #[staticmethod]
    #[pyo3(signature = (path, base = "free"))]
    fn from_urdf(py: Python<'_>, path: std::path::PathBuf, base: &str) -> PyResult<Self> {
        let m = load_urdf(&path, root_joint(base)?).map_err(|e| from_input(py, &e))?;
        Ok(Self::from_model(m))
    }

    /// A model from URDF text (see ``from_urdf``).
    #[staticmethod]
    #[pyo3(signature = (text, base = "free"))]
    fn from_urdf_str(py: Python<'_>, text: &str, base: &str) -> PyResult<Self> {
        let m = parse_urdf(text, root_joint(base)?).map_err(|e| from_input(py, &e))?;
        Ok(Self::from_model(m))
    }

    /// Model name.
    #[getter]
    fn name(&self) -> String {
        self.model.name().to_string()
    }

    /// Configuration size.
    #[getter]
    fn nq(&self) -> usize {
        self.model.nq()
    }

    /// Velocity size (degrees of freedom).
    #[getter]
    fn nv(&self) -> usize {
        self.model.nv()
    }

    /// Number of bodies.
    #[getter]
    fn nb(&self) -> usize {
        self.model.nb()
    }

    /// Body (link) names, in body order.
    #[getter]
    fn body_names(&self) -> Vec<String> {
        self.model.bodies().iter().map(|b| b.name.clone()).collect()
    }

    /// Per body: ``(joint name, joint type, first q index, first v index, nq, nv)``.
    #[getter]
    fn joints(&self) -> Vec<(String, String, usize, usize, usize, usize)> {
        let m = &self.model;
        m.bodies()
            .iter()
            .enumerate()
            .map(|(i, b)| {
                (
                    b.joint_name.clone(),
                    b.joint.type_name().to_string(),
                    m.q_index(i),
                    m.v_index(i),
                    b.joint.nq(),
                    b.joint.nv(),
                )
            })
            .collect()
    }

    /// Total mass [kg].
    #[getter]
    fn total_mass(&self) -> f64 {
        self.model.total_mass()
    }

    /// The neutral configuration (zeros, identity quaternions), shape (nq,).
    fn neutral<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, neutral(&self.model))
    }

    /// Joint-space mass matrix ``M(q)`` (CRBA), shape (nv, nv), symmetric [kg, kg m, kg m^2].
    fn mass_matrix<'py>(&mut self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let nq = self.model.nq();
        with_vector(py, q, "q", nq, |q| {
            Ok(check_configuration(&self.model, "q", q).map(|_| {
                crba(&self.model, &mut self.data, q);
            }))
        })?
        .map_err(|e| from_input(py, &e))?;
        Ok(symmetric(py, &self.data.mass_matrix))
    }

    /// The mass matrix by CRBA (same as ``mass_matrix``; Pinocchio's name).
    fn crba<'py>(&mut self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        self.mass_matrix(py, q)
    }

    /// Bias forces ``h(q, v) = C(q, v) v`` (RNEA at zero acceleration), shape (nv,) [N m; N].
    fn bias<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let zeros = vec![0.0; self.model.nv()];
        self.rnea_impl(py, q, v, None, &zeros)
    }

    /// Inverse dynamics ``tau = M(q) a + h(q, v)`` (RNEA), shape (nv,) [N m; N]; ``a``
    /// [rad/s^2; m/s^2] (a free base: body-frame ``[alpha, a]``, the derivative of ``v``).
    fn rnea<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
        a: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        self.rnea_impl(py, q, v, Some(a), &[])
    }

    /// Forward dynamics by the articulated-body algorithm: accelerations ``dv/dt`` for joint
    /// forces ``tau`` [N m; N], shape (nv,) [rad/s^2; m/s^2].
    fn aba<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
        tau: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let (nq, nv) = (self.model.nq(), self.model.nv());
        with_vector(py, q, "q", nq, |q| {
            with_vector(py, v, "v", nv, |v| {
                with_vector(py, tau, "tau", nv, |tau| {
                    let r = check_configuration(&self.model, "q", q)
                        .and_then(|_| check_vector("v", v, nv))
                        .and_then(|_| check_vector("tau", tau, nv));
                    Ok(r.map(|_| {
                        aba(&self.model, &mut self.data, q, v, tau, None);
                    }))
                })
            })
        })?
        .map_err(|e| from_input(py, &e))?;
        Ok(PyArray1::from_slice(py, self.data.ddq.as_slice()))
    }

    /// The ``6 x nv`` Jacobian of ``body`` (name or index), rows ``[angular; linear]``:
    /// ``frame="world"``: world axes about the world origin (``J v`` is the body's twist seen
    /// at the origin); ``"local"``: body axes about the body origin. [-, m].
    #[pyo3(signature = (q, body, frame = "world"))]
    fn jacobian<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        body: &Bound<'py, PyAny>,
        frame: &str,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let b = self.body(py, body)?;
        let frame = match frame {
            "world" => Frame::World,
            "local" => Frame::Local,
            _ => return Err(PyValueError::new_err(format!("frame must be 'world' or 'local', got '{frame}'"))),
        };
        let nq = self.model.nq();
        with_vector(py, q, "q", nq, |q| {
            self.check_q(py, q)?;
            forward_kinematics(&self.model, &mut self.data, q, None, None);
            body_jacobian(&self.model, &self.data, b, frame, &mut self.jac);
            Ok(matrix(py, &self.jac))
        })
    }

    /// Centre of mass of the whole tree, world frame, shape (3,) [m].
    fn com<'py>(&mut self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let nq = self.model.nq();
        with_vector(py, q, "q", nq, |q| {
            self.check_q(py, q)?;
            forward_kinematics(&self.model, &mut self.data, q, None, None);
            let c = center_of_mass(&self.model, &self.data);
            Ok(PyArray1::from_slice(py, c.as_slice()))
        })
    }

    /// World pose of ``body`` (name or index): ``(R (3, 3), p (3,))`` [-, m].
    fn placement<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        body: &Bound<'py, PyAny>,
    ) -> PyResult<Pose<'py>> {
        let b = self.body(py, body)?;
        let nq = self.model.nq();
        with_vector(py, q, "q", nq, |q| {
            self.check_q(py, q)?;
            forward_kinematics(&self.model, &mut self.data, q, None, None);
            let x = self.data.world_from_body[b];
            let r = DMatrix::from_iterator(3, 3, x.rot.iter().copied());
            Ok((matrix(py, &r), PyArray1::from_slice(py, x.trans.as_slice())))
        })
    }

    /// Spatial momentum about the world origin, world axes: ``[angular (3); linear (3)]``
    /// [kg m^2/s; kg m/s].
    fn momentum<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let (nq, nv) = (self.model.nq(), self.model.nv());
        with_vector(py, q, "q", nq, |q| {
            with_vector(py, v, "v", nv, |v| {
                self.check_q(py, q)?;
                self.check(py, "v", v)?;
                forward_kinematics(&self.model, &mut self.data, q, Some(v), None);
                let h = momentum(&self.model, &self.data);
                Ok(PyArray1::from_slice(py, &[h.ang.x, h.ang.y, h.ang.z, h.lin.x, h.lin.y, h.lin.z]))
            })
        })
    }

    /// Kinetic energy ``v^T M v / 2`` [J].
    fn kinetic_energy(&mut self, py: Python<'_>, q: &Bound<'_, PyAny>, v: &Bound<'_, PyAny>) -> PyResult<f64> {
        let (nq, nv) = (self.model.nq(), self.model.nv());
        with_vector(py, q, "q", nq, |q| {
            with_vector(py, v, "v", nv, |v| {
                self.check_q(py, q)?;
                self.check(py, "v", v)?;
                forward_kinematics(&self.model, &mut self.data, q, Some(v), None);
                Ok(kinetic_energy(&self.model, &self.data))
            })
        })
    }

    fn __repr__(&self) -> String {
        format!(
            "Model(name={:?}, nq={}, nv={}, bodies={})",
            self.model.name(),
            self.model.nq(),
            self.model.nv(),
            self.model.nb()
        )
    }
}

impl PyModel {
    fn rnea_impl<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
        a: Option<&Bound<'py, PyAny>>,
        zeros: &[f64],
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let (nq, nv) = (self.model.nq(), self.model.nv());
        let body = |s: &mut Self, q: &[f64], v: &[f64], a: &[f64]| -> PyResult<detumble::Result<()>> {
            let r = check_configuration(&s.model, "q", q)
                .and_then(|_| check_vector("v", v, nv))
                .and_then(|_| check_vector("a", a, nv));
            if r.is_ok() {
                rnea(&s.model, &mut s.data, q, v, a, None);
            }
            Ok(r)
        };
        with_vector(py, q, "q", nq, |q| {
            with_vector(py, v, "v", nv, |v| match a {
                Some(a) => with_vector(py, a, "a", nv, |a| body(self, q, v, a)),
                None => body(self, q, v, zeros),
            })
        })?
        .map_err(|e| from_input(py, &e))?;
        Ok(PyArray1::from_slice(py, self.data.tau.as_slice()))
    }
}
