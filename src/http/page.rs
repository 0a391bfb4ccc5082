//! Paging, the same for every list: one query, `?offset=&limit=` ([`PageQuery`], taken beside a
//! list's own filter by [`Paged`]), and one answer, [`Page`] (`items`, `total`, `offset`, `limit`).

use super::error::ApiError;
use super::extract::parse_query;
use crate::spec::{FieldError, Invalid};
use axum::extract::FromRequestParts;
use axum::http::request::Parts;
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use utoipa::{IntoParams, ToSchema};

pub use crate::app::limits::MAX_PAGE_LIMIT as MAX_LIMIT;

/// Default page size of every list.
pub const DEFAULT_LIMIT: i64 = 50;

/// `?offset=&limit=` of every list.
#[derive(Debug, Clone, Copy, Default, Deserialize, IntoParams)]
#[serde(deny_unknown_fields)]
#[into_params(parameter_in = Query)]
pub struct PageQuery {
    /// Items to skip (default 0).
    #[param(minimum = 0)]
    pub offset: Option<i64>,
    /// Most items to return (default 50, at most 500).
    #[param(minimum = 1, maximum = 500)]
    pub limit: Option<i64>,
}

impl PageQuery {
    /// The validated page.
    pub fn page(&self) -> Result<crate::db::Page, ApiError> {
        let mut errors = Vec::new();
        let offset = self.offset.unwrap_or(0);
        let limit = self.limit.unwrap_or(DEFAULT_LIMIT);
        if offset < 0 {
            errors.push(FieldError { pointer: "/offset".into(), message: "must be a whole number >= 0".into() });
        }
        if !(1..=MAX_LIMIT).contains(&limit) {
            errors.push(FieldError {
                pointer: "/limit".into(),
                message: format!("must be a whole number in [1, {MAX_LIMIT}]"),
            });
        }
        if errors.is_empty() { Ok(crate::db::Page { offset, limit }) } else { Err(Invalid(errors).into()) }
    }
}

/// A list's query: its filter `F` (a struct of its own parameters, strict about unknown ones) and
/// the validated [`PageQuery`]. Document both: `params(F, PageQuery)`.
///
/// The query is split by name, `offset` and `limit` on one side and every other parameter on the
/// other, rather than `F` flattening a `PageQuery`: serde does not support `deny_unknown_fields`
/// with `flatten`, and serde_urlencoded hands a flattened struct its numbers as strings, which `i64`
/// fields refuse.
#[derive(Debug, Clone)]
pub struct Paged<F>(pub crate::db::Page, pub F);

impl<F: DeserializeOwned, S: Send + Sync> FromRequestParts<S> for Paged<F> {
    type Rejection = ApiError;

    async fn from_request_parts(parts: &mut Parts, _state: &S) -> Result<Self, Self::Rejection> {
        let query = parts.uri.query().unwrap_or("");
        let (paging, filter): (Vec<&str>, Vec<&str>) = query.split('&').partition(|pair| {
            form_urlencoded::parse(pair.as_bytes()).next().is_some_and(|(name, _)| name == "offset" || name == "limit")
        });
        let filter = parse_query::<F>(&filter.join("&")).map_err(|e| with_paging_names::<F>(e, &filter))?;
        let page = parse_query::<PageQuery>(&paging.join("&"))?.page()?;
        Ok(Paged(page, filter))
    }
}

/// Lists the paging parameters too where `F` refuses a parameter it does not know: the message of
/// an unknown parameter names every parameter of the list, as it did when each filter had its own
/// `offset` and `limit`.
fn with_paging_names<F: DeserializeOwned>(error: ApiError, filter: &[&str]) -> ApiError {
    let ApiError::Invalid(mut errors) = error else { return error };
    let known = field_names::<F>();
    for e in &mut errors {
        let unknown = filter
            .iter()
            .filter_map(|pair| form_urlencoded::parse(pair.as_bytes()).next().map(|(name, _)| name))
            .find(|name| {
                !known.contains(&name.as_ref())
                    && e.pointer == format!("/{}", name.replace('~', "~0").replace('/', "~1"))
            });
        if let Some(name) = unknown {
            let names: Vec<String> = known.iter().chain(&["offset", "limit"]).map(|n| format!("`{n}`")).collect();
            e.message = format!("unknown field `{name}`, expected one of {}", names.join(", "));
        }
    }
    ApiError::Invalid(errors)
}

/// The field names of a struct's derived `Deserialize` (what it hands to `deserialize_struct`).
fn field_names<T: DeserializeOwned>() -> &'static [&'static str] {
    use serde::de::{Deserializer, Error, Visitor, value};
    struct Probe<'a>(&'a mut &'static [&'static str]);
    impl<'de> Deserializer<'de> for Probe<'_> {
        type Error = value::Error;
        fn deserialize_any<V: Visitor<'de>>(self, _: V) -> Result<V::Value, value::Error> {
            Err(value::Error::custom("not a struct"))
        }
        fn deserialize_struct<V: Visitor<'de>>(
            self,
            _: &'static str,
            fields: &'static [&'static str],
            _: V,
        ) -> Result<V::Value, value::Error> {
            *self.0 = fields;
            Err(value::Error::custom("probed"))
        }
        serde::forward_to_deserialize_any! {
            bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string bytes byte_buf option unit
            unit_struct newtype_struct seq tuple tuple_struct map enum identifier ignored_any
        }
    }
    let mut fields: &'static [&'static str] = &[];
    let _ = T::deserialize(Probe(&mut fields));
    fields
}

/// A page of a list: newest first, except a search's trials, which are in trial order.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct Page<T> {
    /// The items of this page.
    pub items: Vec<T>,
    /// How many match in all.
    pub total: i64,
    /// Items skipped.
    pub offset: i64,
    /// Page size.
    pub limit: i64,
}

impl<T> Page<T> {
    /// The `items` of the page `page` of a list of `total` matching items.
    pub fn new(items: Vec<T>, total: i64, page: crate::db::Page) -> Self {
        Page { items, total, offset: page.offset, limit: page.limit }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, Deserialize)]
    #[serde(deny_unknown_fields)]
    struct Filter {
        status: Option<String>,
        name: Option<String>,
    }

    async fn paged(query: &str) -> Result<Paged<Filter>, ApiError> {
        let request = axum::http::Request::builder().uri(format!("/api/x?{query}")).body(()).unwrap();
        Paged::<Filter>::from_request_parts(&mut request.into_parts().0, &()).await
    }

    fn errors(result: Result<Paged<Filter>, ApiError>) -> Vec<(String, String)> {
        match result {
            Err(ApiError::Invalid(errors)) => errors.into_iter().map(|e| (e.pointer, e.message)).collect(),
            other => panic!("not invalid: {other:?}"),
        }
    }

    #[tokio::test]
    async fn the_page_and_the_filter_come_from_one_query() {
        let Paged(page, filter) = paged("name=a&limit=2&status=queued").await.unwrap();
        assert_eq!(page, crate::db::Page { offset: 0, limit: 2 });
        assert_eq!((filter.status.as_deref(), filter.name.as_deref()), (Some("queued"), Some("a")));
        let Paged(page, _) = paged("").await.unwrap();
        assert_eq!(page, crate::db::Page { offset: 0, limit: DEFAULT_LIMIT });
    }

    #[tokio::test]
    async fn invalid_pages_and_unknown_parameters_are_reported_at_their_names() {
        let both = errors(paged("limit=0&offset=-1").await);
        assert_eq!(both.iter().map(|(p, _)| p.as_str()).collect::<Vec<_>>(), ["/offset", "/limit"]);
        assert_eq!(errors(paged("limit=ten").await)[0].1, "must be a whole number in [1, 500]");
        assert_eq!(
            errors(paged("status=queued&limt=5").await),
            [("/limt".to_string(), "unknown field `limt`, expected one of `status`, `name`, `offset`, `limit`".into())]
        );
    }
}
