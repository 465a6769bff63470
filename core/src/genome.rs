//! Genome schema: the genes of a design, their bounds, integer genes and genes that are
//! active only when a count gene (for example a number of hole layers, thesis 3.3.1,
//! Table 3.1) is large enough. The schema validates genomes and gives their canonical
//! form (inactive genes removed), which identifies designs for de-duplication.

use crate::field::FieldError;
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// One gene: a named design variable with closed bounds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GeneSpec {
    /// Name used in configs, logs and result tables (for example `x1`).
    pub name: String,
    /// Lower bound (inclusive).
    pub lower: f64,
    /// Upper bound (inclusive); equal to `lower` for a fixed gene.
    pub upper: f64,
    /// Integer gene: only whole values between the bounds are valid.
    #[serde(default)]
    pub integer: bool,
    /// The gene is active only when the named integer gene is at least `at_least`.
    #[serde(default)]
    pub active_when: Option<Activation>,
}

impl GeneSpec {
    /// A continuous gene between `lower` and `upper`, always active.
    pub fn continuous(name: &str, lower: f64, upper: f64) -> Self {
        Self {
            name: name.into(),
            lower,
            upper,
            integer: false,
            active_when: None,
        }
    }
}

/// Activation rule of a gene that belongs to an optional block of the genome.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Activation {
    /// Name of an earlier integer gene (the count gene).
    pub gene: String,
    /// The gene is active when the count gene's value is `>= at_least`.
    pub at_least: f64,
}

/// The ordered genes of a design.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(transparent)]
pub struct GenomeSchema {
    pub genes: Vec<GeneSpec>,
}

/// A genome that the schema rejects.
#[derive(Debug, Error, PartialEq)]
pub enum GenomeError {
    #[error("genome has {found} genes, the schema has {expected}")]
    WrongLength { found: usize, expected: usize },
    #[error("gene {name} is not a finite number ({value})")]
    NotFinite { name: String, value: f64 },
    #[error("gene {name} = {value} is outside [{lower}, {upper}]")]
    OutOfBounds {
        name: String,
        value: f64,
        lower: f64,
        upper: f64,
    },
    #[error("integer gene {name} = {value} is not a whole number")]
    NotInteger { name: String, value: f64 },
}

impl GenomeSchema {
    pub fn new(genes: Vec<GeneSpec>) -> Result<Self, FieldError> {
        let schema = Self { genes };
        schema.validate()?;
        Ok(schema)
    }

    pub fn len(&self) -> usize {
        self.genes.len()
    }

    pub fn is_empty(&self) -> bool {
        self.genes.is_empty()
    }

    /// Checks names, bounds and activation rules; errors name the gene as `genes[i].field`.
    pub fn validate(&self) -> Result<(), FieldError> {
        let err = |i: usize, field: &str, message: String| {
            FieldError::new(format!("genes[{i}].{field}"), message)
        };
        if self.genes.is_empty() {
            return Err(FieldError::new("genes", "at least one gene is required"));
        }
        for (i, gene) in self.genes.iter().enumerate() {
            if gene.name.is_empty()
                || !gene
                    .name
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || c == '_')
            {
                return Err(err(
                    i,
                    "name",
                    format!(
                        "{:?} must be non-empty and use only letters, digits and '_'",
                        gene.name
                    ),
                ));
            }
            if self.genes[..i].iter().any(|g| g.name == gene.name) {
                return Err(err(i, "name", format!("{:?} is used twice", gene.name)));
            }
            if !gene.lower.is_finite() {
                return Err(err(
                    i,
                    "lower",
                    format!("must be a finite number, got {}", gene.lower),
                ));
            }
            if !gene.upper.is_finite() {
                return Err(err(
                    i,
                    "upper",
                    format!("must be a finite number, got {}", gene.upper),
                ));
            }
            if !(gene.upper - gene.lower).is_finite() {
                return Err(err(
                    i,
                    "upper",
                    format!(
                        "the range upper - lower must be a finite number, got [{:?}, {:?}] (mutation steps scale with it)",
                        gene.lower, gene.upper
                    ),
                ));
            }
            if gene.lower > gene.upper {
                return Err(err(
                    i,
                    "upper",
                    format!(
                        "must be >= lower ({}), got {} (inverted bounds)",
                        gene.lower, gene.upper
                    ),
                ));
            }
            if gene.integer {
                if gene.lower.fract() != 0.0 || gene.upper.fract() != 0.0 {
                    return Err(err(
                        i,
                        "lower",
                        format!(
                            "bounds of an integer gene must be whole numbers, got [{}, {}]",
                            gene.lower, gene.upper
                        ),
                    ));
                }
                if gene.lower.abs() > 1e15 || gene.upper.abs() > 1e15 {
                    return Err(err(
                        i,
                        "upper",
                        "integer bounds must lie within +/-1e15".into(),
                    ));
                }
            }
            if let Some(rule) = &gene.active_when {
                let Some(count) = self.genes[..i].iter().find(|g| g.name == rule.gene) else {
                    return Err(err(
                        i,
                        "active_when.gene",
                        format!(
                            "{:?} must name an earlier integer gene of the schema",
                            rule.gene
                        ),
                    ));
                };
                if !count.integer {
                    return Err(err(
                        i,
                        "active_when.gene",
                        format!("{:?} must be an integer gene", rule.gene),
                    ));
                }
                if !rule.at_least.is_finite() {
                    return Err(err(
                        i,
                        "active_when.at_least",
                        "must be a finite number".into(),
                    ));
                }
            }
        }
        Ok(())
    }

    /// Whether each gene is active for this genome (genes without a rule always are).
    /// The genome must have the schema's length.
    pub fn active_mask(&self, genome: &[f64]) -> Vec<bool> {
        self.genes
            .iter()
            .map(|gene| match &gene.active_when {
                None => true,
                Some(rule) => self
                    .genes
                    .iter()
                    .position(|g| g.name == rule.gene)
                    .and_then(|k| genome.get(k))
                    .is_some_and(|&count| count >= rule.at_least),
            })
            .collect()
    }

    /// Checks a genome from the network or a file: length, finite, in bounds, integral.
    pub fn check(&self, genome: &[f64]) -> Result<(), GenomeError> {
        if genome.len() != self.genes.len() {
            return Err(GenomeError::WrongLength {
                found: genome.len(),
                expected: self.genes.len(),
            });
        }
        for (gene, &value) in self.genes.iter().zip(genome) {
            if !value.is_finite() {
                return Err(GenomeError::NotFinite {
                    name: gene.name.clone(),
                    value,
                });
            }
            if value < gene.lower || value > gene.upper {
                return Err(GenomeError::OutOfBounds {
                    name: gene.name.clone(),
                    value,
                    lower: gene.lower,
                    upper: gene.upper,
                });
            }
            if gene.integer && value.fract() != 0.0 {
                return Err(GenomeError::NotInteger {
                    name: gene.name.clone(),
                    value,
                });
            }
        }
        Ok(())
    }

    /// The genome with inactive genes replaced by `None`: two genomes that differ only in
    /// inactive genes describe the same design.
    pub fn canonical(&self, genome: &[f64]) -> Vec<Option<f64>> {
        self.active_mask(genome)
            .into_iter()
            .zip(genome)
            .map(|(active, &value)| active.then_some(value))
            .collect()
    }

    /// A key that identifies the design bit for bit (inactive genes erased); `-0.0` and
    /// `0.0` are the same design.
    pub fn design_key(&self, genome: &[f64]) -> Vec<u64> {
        self.canonical(genome)
            .into_iter()
            .map(|gene| match gene {
                Some(0.0) => 0,
                Some(v) => v.to_bits(),
                None => u64::MAX,
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn gene(name: &str, lower: f64, upper: f64) -> GeneSpec {
        GeneSpec::continuous(name, lower, upper)
    }

    fn layered() -> GenomeSchema {
        let mut layers = gene("layers", 1.0, 3.0);
        layers.integer = true;
        let mut genes = vec![layers];
        for l in 1..=3 {
            let mut g = gene(&format!("r{l}"), 0.0, 1.0);
            g.active_when = Some(Activation {
                gene: "layers".into(),
                at_least: l as f64,
            });
            genes.push(g);
        }
        GenomeSchema::new(genes).unwrap()
    }

    #[test]
    fn inverted_bounds_name_the_field() {
        let err = GenomeSchema::new(vec![gene("a", 0.0, 1.0), gene("b", 2.0, 1.0)]).unwrap_err();
        assert_eq!(err.field, "genes[1].upper");
        let huge = GenomeSchema {
            genes: vec![gene("x", -1.7e308, 1.7e308)],
        };
        assert_eq!(huge.validate().unwrap_err().field, "genes[0].upper");
        assert!(err.message.contains("inverted"));
    }

    #[test]
    fn non_finite_and_duplicate_names_are_rejected() {
        assert_eq!(
            GenomeSchema::new(vec![gene("a", f64::NAN, 1.0)])
                .unwrap_err()
                .field,
            "genes[0].lower"
        );
        assert_eq!(
            GenomeSchema::new(vec![gene("a", 0.0, 1.0), gene("a", 0.0, 1.0)])
                .unwrap_err()
                .field,
            "genes[1].name"
        );
        assert!(GenomeSchema::new(vec![]).is_err());
    }

    #[test]
    fn activation_must_refer_to_an_earlier_integer_gene() {
        let mut g = gene("r", 0.0, 1.0);
        g.active_when = Some(Activation {
            gene: "n".into(),
            at_least: 1.0,
        });
        let err = GenomeSchema::new(vec![g.clone(), gene("n", 0.0, 2.0)]).unwrap_err();
        assert_eq!(err.field, "genes[0].active_when.gene");
        let err = GenomeSchema::new(vec![gene("n", 0.0, 2.0), g]).unwrap_err();
        assert!(err.message.contains("integer"));
    }

    #[test]
    fn variable_length_genome_masks_inactive_genes() {
        let schema = layered();
        assert_eq!(
            schema.active_mask(&[2.0, 0.1, 0.2, 0.3]),
            vec![true, true, true, false]
        );
        // Same design when only inactive genes differ.
        assert_eq!(
            schema.design_key(&[1.0, 0.5, 0.2, 0.3]),
            schema.design_key(&[1.0, 0.5, 0.9, 0.7])
        );
        assert_ne!(
            schema.design_key(&[2.0, 0.5, 0.2, 0.3]),
            schema.design_key(&[2.0, 0.5, 0.9, 0.3])
        );
    }

    #[test]
    fn genome_checks() {
        let schema = layered();
        assert!(schema.check(&[1.0, 0.0, 0.0, 0.0]).is_ok());
        assert!(matches!(
            schema.check(&[1.0, 0.0]),
            Err(GenomeError::WrongLength { .. })
        ));
        assert!(matches!(
            schema.check(&[1.5, 0.0, 0.0, 0.0]),
            Err(GenomeError::NotInteger { .. })
        ));
        assert!(matches!(
            schema.check(&[1.0, f64::INFINITY, 0.0, 0.0]),
            Err(GenomeError::NotFinite { .. })
        ));
        assert!(matches!(
            schema.check(&[4.0, 0.0, 0.0, 0.0]),
            Err(GenomeError::OutOfBounds { .. })
        ));
    }
}
