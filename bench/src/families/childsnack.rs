//! Childsnack (IPC 2014): sandwiches made in the kitchen, some gluten-free, carried on trays to
//! waiting children; allergic children need gluten-free ones.

use super::rng::Rng;
use std::fmt::Write;

const DOMAIN: &str = "(define (domain child-snack)
  (:requirements :typing :equality)
  (:types child bread-portion content-portion sandwich tray place)
  (:constants kitchen - place)
  (:predicates (at_kitchen_bread ?b - bread-portion) (at_kitchen_content ?c - content-portion)
               (at_kitchen_sandwich ?s - sandwich) (no_gluten_bread ?b - bread-portion)
               (no_gluten_content ?c - content-portion) (ontray ?s - sandwich ?t - tray)
               (no_gluten_sandwich ?s - sandwich) (allergic_gluten ?c - child)
               (not_allergic_gluten ?c - child) (served ?c - child) (waiting ?c - child ?p - place)
               (at ?t - tray ?p - place) (notexist ?s - sandwich))
  (:action make_sandwich_no_gluten
    :parameters (?s - sandwich ?b - bread-portion ?c - content-portion)
    :precondition (and (at_kitchen_bread ?b) (at_kitchen_content ?c) (no_gluten_bread ?b)
                       (no_gluten_content ?c) (notexist ?s))
    :effect (and (not (at_kitchen_bread ?b)) (not (at_kitchen_content ?c)) (at_kitchen_sandwich ?s)
                 (no_gluten_sandwich ?s) (not (notexist ?s))))
  (:action make_sandwich
    :parameters (?s - sandwich ?b - bread-portion ?c - content-portion)
    :precondition (and (at_kitchen_bread ?b) (at_kitchen_content ?c) (notexist ?s))
    :effect (and (not (at_kitchen_bread ?b)) (not (at_kitchen_content ?c)) (at_kitchen_sandwich ?s)
                 (not (notexist ?s))))
  (:action put_on_tray
    :parameters (?s - sandwich ?t - tray)
    :precondition (and (at_kitchen_sandwich ?s) (at ?t kitchen))
    :effect (and (not (at_kitchen_sandwich ?s)) (ontray ?s ?t)))
  (:action serve_sandwich_no_gluten
    :parameters (?s - sandwich ?c - child ?t - tray ?p - place)
    :precondition (and (allergic_gluten ?c) (ontray ?s ?t) (waiting ?c ?p) (no_gluten_sandwich ?s) (at ?t ?p))
    :effect (and (not (ontray ?s ?t)) (served ?c)))
  (:action serve_sandwich
    :parameters (?s - sandwich ?c - child ?t - tray ?p - place)
    :precondition (and (not_allergic_gluten ?c) (waiting ?c ?p) (ontray ?s ?t) (at ?t ?p))
    :effect (and (not (ontray ?s ?t)) (served ?c)))
  (:action move_tray
    :parameters (?t - tray ?p1 ?p2 - place)
    :precondition (and (at ?t ?p1))
    :effect (and (not (at ?t ?p1)) (at ?t ?p2))))
";

/// Domain and problem with `children` children at three tables, 40% of them allergic, as the
/// IPC 2014 generator's defaults; sandwiches number 1.3× the children.
pub fn generate(children: usize, seed: u64) -> (String, String) {
    let mut rng = Rng::new(seed);
    let allergic = (children * 2).div_ceil(5);
    let sandwiches = (children * 13).div_ceil(10);
    let trays = 2 + children / 10;
    let tables = 3;
    let mut p =
        format!("(define (problem childsnack-{children})\n  (:domain child-snack)\n  (:objects");
    for (prefix, n, ty) in [
        ("child", children, "child"),
        ("bread", children, "bread-portion"),
        ("content", children, "content-portion"),
        ("tray", trays, "tray"),
        ("table", tables, "place"),
        ("sandw", sandwiches, "sandwich"),
    ] {
        for i in 1..=n {
            let _ = write!(p, " {prefix}{i}");
        }
        let _ = write!(p, " - {ty}");
    }
    p.push_str(")\n  (:init");
    for i in 1..=children {
        let _ = write!(
            p,
            " (at_kitchen_bread bread{i}) (at_kitchen_content content{i})"
        );
    }
    let mut gluten_free_bread: Vec<usize> = (1..=children).collect();
    rng.shuffle(&mut gluten_free_bread);
    let mut gluten_free_content = gluten_free_bread.clone();
    rng.shuffle(&mut gluten_free_content);
    for i in 0..allergic {
        let _ = write!(
            p,
            " (no_gluten_bread bread{}) (no_gluten_content content{})",
            gluten_free_bread[i], gluten_free_content[i]
        );
    }
    let mut kids: Vec<usize> = (1..=children).collect();
    rng.shuffle(&mut kids);
    for (i, &c) in kids.iter().enumerate() {
        let which = if i < allergic {
            "allergic_gluten"
        } else {
            "not_allergic_gluten"
        };
        let _ = write!(
            p,
            "\n    ({which} child{c}) (waiting child{c} table{})",
            rng.below(tables) + 1
        );
    }
    for t in 1..=trays {
        let _ = write!(p, " (at tray{t} kitchen)");
    }
    for s in 1..=sandwiches {
        let _ = write!(p, " (notexist sandw{s})");
    }
    p.push_str(")\n  (:goal (and");
    for c in 1..=children {
        let _ = write!(p, " (served child{c})");
    }
    p.push_str(")))\n");
    (DOMAIN.to_string(), p)
}
