from django.urls import path

from evalsite.analysis import views

urlpatterns = [
    path("<slug:slug>/results/", views.results_page, name="results-page"),
    path("<slug:slug>/design/", views.design_page, name="design-page"),
    path("<slug:slug>/results.json", views.results_json, name="results-json"),
    path("<slug:slug>/results.csv", views.results_csv_view, name="results-csv"),
    path("<slug:slug>/responses.<str:fmt>", views.responses_export, name="responses-export"),
    path("<slug:slug>/figures/<str:name>.<str:fmt>", views.figure, name="results-figure"),
]
